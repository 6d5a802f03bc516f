/* The MPI distributor (docs/mpi.md): gearbench/distribute.h over MPI_COMM_WORLD, for the
 * gearbench executable only (libgearbench holds no MPI). Built when CMake finds MPI; the
 * CLI's sweep and fit use it when an MPI launcher (mpirun, srun) started the process.
 * Every function here is called from the main thread (MPI_THREAD_FUNNELED: the OpenMP
 * threads of the library never call MPI). */
#ifndef GB_MPI_H
#define GB_MPI_H

#include "gearbench/distribute.h"

/* MPI_Init_thread (MPI_THREAD_FUNNELED) and the distributor of a duplicate of
 * MPI_COMM_WORLD; NULL with a message (gb_error_set, GB_ECONFIG) when MPI cannot start or
 * gives less than MPI_THREAD_FUNNELED. Once per process. */
const gb_distributor *gb_mpi_begin(int *argc, char ***argv);

/* The end of a distributed command with this rank's exit code rc: every rank waits in a
 * barrier for the others. A rank with rc == 0 waits as long as it takes (rank 0 may still
 * be writing the outputs). A rank with rc != 0 waits at most timeout_s: if the others
 * have not all arrived by then, they are waiting in a collective that this rank left, so
 * it calls on_timeout(user) (may be NULL: say why), then MPI_Abort(rc). Once all are
 * there: MPI_Finalize, and rc is returned. */
int gb_mpi_end(const gb_distributor *d, int rc, double timeout_s, void (*on_timeout)(void *),
               void *user);

#endif
