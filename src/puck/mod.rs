//! The puck juggler of Bühler, Koditschek and Kindlmann (work in progress: see issue 5).
