/* The table of recording drivers (see driver.h): the drivers in probe order, the
 * driver of a format and the writer a file name selects. It only names the drivers;
 * drivers.c dispatches through it, and no driver calls back into this file. */
#include "gearbench/recording.h"
#include "driver.h"

#include <stddef.h>
#include <string.h>
#include <strings.h>

/* Probe order matters where one format hides inside another: a MAT v7.3 file is HDF5
 * behind a MATLAB header, and libsndfile reads some MAT v4/v5 files as audio; the text
 * formats come before libsndfile, which accepts almost anything as raw audio. */
const gb_io_driver *const gb_io_drivers[] = {
    &gb_io_driver_mat,
    &gb_io_driver_hdf5,
    &gb_io_driver_tdms,
    &gb_io_driver_uff58,
    &gb_io_driver_csv,
    &gb_io_driver_sndfile,
    NULL
};

const gb_io_driver *gb_io_driver_of(gb_format format)
{
    for (size_t k = 0; gb_io_drivers[k] != NULL; k++)
        if (gb_io_drivers[k]->format == format)
            return gb_io_drivers[k];
    return NULL;
}

/* The writer a name ending selects (GB_FORMAT_AUTO); HDF5 for every other name. */
const gb_io_driver *gb_io_writer_for(const char *path)
{
    const size_t len = strlen(path);
    for (size_t k = 0; gb_io_drivers[k] != NULL; k++) {
        const char *const *ext = gb_io_drivers[k]->extensions;
        for (size_t e = 0; ext != NULL && ext[e] != NULL; e++) {
            const size_t el = strlen(ext[e]);
            if (len > el && strcasecmp(path + len - el, ext[e]) == 0)
                return gb_io_drivers[k];
        }
    }
    return &gb_io_driver_hdf5;
}

gb_format gb_recording_format_for_path(const char *path)
{
    return path != NULL ? gb_io_writer_for(path)->format : GB_FORMAT_HDF5;
}
