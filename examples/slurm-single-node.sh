#!/usr/bin/env bash
# Runs examples/slurm.sbatch on a real, one-node Slurm cluster on this machine (Debian's
# slurm-wlm: munged, slurmctld and slurmd started here, as root), merges the shards in a
# dependent job, and checks that the merge is the committed unsharded certificate, byte for byte.
#
#   cargo build --release && examples/slurm-single-node.sh
#
# It needs root (apt-get, the daemons) and leaves the daemons running; its files are in $work.
set -euo pipefail
repo=$(cd "$(dirname "$0")/.." && pwd)
bin=${BIN:-$repo/target/release}
work=${WORK:-$(mktemp -d /tmp/impactcert-slurm.XXXXXX)}
command -v sbatch >/dev/null || DEBIAN_FRONTEND=noninteractive apt-get install -y -q slurm-wlm >/dev/null
mkdir -p "$work"/{spool/ctld,spool/d,log} /run/munge
chown munge:munge /run/munge
pgrep -x munged >/dev/null || munged --force
host=$(hostname -s)
cpus=$(nproc)
cat >"$work/slurm.conf" <<EOF
ClusterName=impactcert
SlurmctldHost=$host
SlurmUser=root
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
StateSaveLocation=$work/spool/ctld
SlurmdSpoolDir=$work/spool/d
SlurmctldLogFile=$work/log/slurmctld.log
SlurmdLogFile=$work/log/slurmd.log
ReturnToService=2
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
NodeName=$host CPUs=$cpus State=UNKNOWN
PartitionName=batch Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF=$work/slurm.conf
slurmctld -f "$SLURM_CONF"
slurmd -f "$SLURM_CONF"
until sinfo -h -o %T 2>/dev/null | grep -qx idle; do sleep 1; done
sinfo --version
cd "$work"
export PATH=$bin:$PATH
shards=$(sbatch --parsable --array=1-4 "$repo/examples/slurm.sbatch")
merge=$(sbatch --parsable --dependency=afterok:"$shards" --kill-on-invalid-dep=yes --wrap 'impactcert merge parts/*.json --out merged')
while squeue -h -j "$shards,$merge" 2>/dev/null | grep -q .; do sleep 1; done
cmp merged/oscillator_alpha-0-0.3333333324.json "$repo/certificates/oscillator_alpha-0-0.3333333324.json"
impactcheck parts/*.json merged/*.json >/dev/null
echo "slurm: 4 array tasks (job $shards) and the merge (job $merge) wrote the unsharded certificate, byte for byte; all valid"
