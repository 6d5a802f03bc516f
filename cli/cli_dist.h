/* The ranks of a distributed sweep or fit (docs/mpi.md): MPI's when the executable is
 * built with MPI and an MPI launcher (mpirun, srun) started it, else the serial one. */
#ifndef CLI_DIST_H
#define CLI_DIST_H

#include "gearbench/distribute.h"

/* 0 and *d the distributor; else the exit code (64: launched by mpirun with several
 * ranks but built without MPI, so that each rank would run the whole job; 78: MPI does
 * not start), after the message. Ranks other than 0 print nothing from here on: their
 * stdout goes nowhere, their stderr is kept for cli_dist_end. */
int cli_dist_begin(const char *cmd, const gb_distributor **d);

/* The end of the command with this rank's exit code: with MPI, the ranks meet (a failed
 * rank that the others do not join within 10 s says so on stderr and ends the job with
 * its code: they are waiting in a collective it left) and MPI is finalised. Returns rc. */
int cli_dist_end(const gb_distributor *d, int rc);

#endif
