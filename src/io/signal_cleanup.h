/* src/io/signal_cleanup.h — the temporary outputs a fatal signal removes (not public):
 * the output folders being built (outdir.c) and the files being written under a
 * temporary name (atomic_file.c) register their path here; gb_output_dir_cleanup_signal,
 * which cli/main.c's SIGINT/SIGTERM/SIGHUP handler calls, removes every registered one
 * with system calls only (docs/robustness.md, "Outputs and faults"). */
#ifndef GB_IO_SIGNAL_CLEANUP_H
#define GB_IO_SIGNAL_CLEANUP_H

/* A slot for path (a file or a folder tree), or -1 when the path is too long or every
 * slot is taken (then only the next run's leftover sweep removes it). Thread-safe. */
int gb_io_cleanup_register(const char *path);
/* Forget the slot (-1: nothing); the path is no longer removed on a signal. */
void gb_io_cleanup_release(int slot);
/* Remove `name` in folder dfd, whatever it is (file, link, folder tree), with system
 * calls only, so that a signal handler may call it. 0 when gone. */
int gb_io_remove_entry(int dfd, const char *name);

#endif
