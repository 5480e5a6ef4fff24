# Sourced by the job scripts: MPI as root on small machines (see docs/user-guide.md).
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
export OMPI_MCA_rmaps_base_oversubscribe=1
# Reference BLAS threads would fight MPI ranks for the cores.
export OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1
