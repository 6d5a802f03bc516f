/* gearbench/data.h — where the shipped data lives at run time: the default parameter file
 * (worm-gear.ini), the mesh stiffness surface it names, the demo campaign. Nothing is
 * compiled in from the source tree; the data folder is looked for, in this order
 * (docs/library.md, "Data lookup"):
 *   1. $GEARBENCH_DATA_DIR when set and not empty, and then only it (a wrong value is an
 *      error, not a reason to look elsewhere);
 *   2. beside the shared library that holds this code (found with dladdr): LIBDIR/../share/
 *      gearbench as installed (the relative path from the install libdir to the install
 *      datadir), then LIBDIR/share/gearbench (the build tree links its datasets/ there);
 *   3. beside the running executable (/proc/self/exe), which is where the code is when
 *      it was linked statically: BINDIR/../share/gearbench, then BINDIR/share/gearbench;
 *   4. the install data folder configured at build time (CMAKE_INSTALL_FULL_DATADIR/
 *      gearbench, /usr/local/share/gearbench by default).
 * Rules 2 and 3 make a moved prefix work (`cmake --install build --prefix /elsewhere`).
 * Paths are returned canonical (realpath: no symbolic links, no "..").
 * Thread safety: both functions read the environment and the file system only; safe from
 * any thread while no thread changes GEARBENCH_DATA_DIR. */
#ifndef GEARBENCH_DATA_H
#define GEARBENCH_DATA_H

#include "gearbench/api.h"

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* The first candidate folder above that exists, canonical, into buf[n].
 * GB_ENOINPUT naming every candidate when none does (or naming $GEARBENCH_DATA_DIR when
 * it is set and is not a folder); GB_EINVAL when buf is NULL or too small. */
GB_API int gb_data_dir(char *buf, size_t n);

/* The shipped file `name`, relative to the data folder ("worm-gear.ini",
 * "campaign/campaign.ini"): the first candidate folder above where it is readable,
 * as "FOLDER/name" with FOLDER canonical, into buf[n]. GB_ENOINPUT naming the file and
 * every folder tried when none has it; GB_EINVAL when name is NULL, empty or absolute,
 * or buf is NULL or too small. */
GB_API int gb_data_path(const char *name, char *buf, size_t n);

#ifdef __cplusplus
}
#endif
#endif
