//! The puck juggler of Bühler, Koditschek & Kindlmann (1988): a puck on a frictionless inclined
//! plane batted by a bar turning about the origin (issue 5, `proofs/puck.md`).
//!
//! Modules, one concept each:
//! - [`model`]: the impact map (1)–(3) and the discrete control system (4);
//! - [`dual`]: forward-mode dual numbers, for the Jacobians;
//! - [`task`]: the task point w*, the fixing input u* (Proposition 3.1), parameter boxes;
//! - [`jacobian`]: A = D_w f, B = D_u f by AD, and the paper's matrices;
//! - [`krawczyk`]: the fixed point of the closed loop by a Krawczyk box;
//! - [`imatrix`]: interval matrices (determinant, characteristic polynomial, Cholesky);
//! - [`controllability`]: Proposition 3.2 by a 4 × 4 minor, and κ(C);
//! - [`poles`]: pole placement for the affine law (5);
//! - [`lyapunov`]: the discrete Lyapunov equation and the spectral-radius certificate;
//! - [`containment`]: the claim on S_r (invariance, contraction, physical bounds);
//! - [`radius`]: the search for the largest certified r;
//! - [`analysis`]: the five claims of one task point;
//! - [`simulate`]: floating-point closed-loop orbits, the outer estimate, continuous flight;
//! - [`certificate`]: the puck certificate (`proofs/puck-certificate-format.md`);
//! - [`sweep`]: the map of the task plane and its plot;
//! - [`show`]: numbers in the report (bounds rounded the safe way, no binary noise);
//! - [`cli`]: the `puck` command.

pub mod analysis;
pub mod certificate;
pub mod cli;
pub mod containment;
pub mod controllability;
pub mod dual;
pub mod imatrix;
pub mod jacobian;
pub mod krawczyk;
pub mod lyapunov;
pub mod model;
pub mod poles;
pub mod radius;
pub mod show;
pub mod simulate;
pub mod sweep;
pub mod task;
