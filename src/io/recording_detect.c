/* Which reader a file needs, decided by its content (SPEC section 2: "detected by
 * content, not only extension"): the HDF5 superblock signature, a CSV header starting
 * with `time_s`, else whatever libsndfile recognises. Also the read/write dispatch. */
#include "gearbench/recording.h"
#include "gearbench/error.h"
#include "recording_internal.h"

#include <ctype.h>
#include <errno.h>
#include <stdio.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <sndfile.h>

int gb_io_looks_like_hdf5(const char *path, off_t file_size)
{
    static const unsigned char sig[8] = { 0x89, 'H', 'D', 'F', '\r', '\n', 0x1a, '\n' };
    FILE *fp = fopen(path, "rb");
    if (fp == NULL)
        return 0;
    int found = 0;
    /* HDF5 looks for the superblock at 0 and at every power of two from 512 on (a
     * user block may precede it). */
    for (off_t off = 0; !found && off + 8 <= file_size; off = off ? off * 2 : 512) {
        unsigned char buf[8];
        if (fseeko(fp, off, SEEK_SET) != 0 || fread(buf, 1, 8, fp) != 8)
            break;
        found = memcmp(buf, sig, 8) == 0;
        if (off > (off_t)1 << 60)
            break;
    }
    fclose(fp);
    return found;
}

int gb_io_looks_like_csv(const char *path)
{
    FILE *fp = fopen(path, "rb");
    if (fp == NULL)
        return 0;
    /* Comments may precede the header; 64 KiB of them is plenty. */
    char buf[65536];
    size_t n = fread(buf, 1, sizeof buf - 1, fp);
    fclose(fp);
    buf[n] = '\0';
    size_t i = 0;
    if (n >= 3 && memcmp(buf, "\xEF\xBB\xBF", 3) == 0)
        i = 3;
    while (i < n) {
        if (buf[i] == '#' || buf[i] == '\r' || buf[i] == '\n') {
            const char *nl = memchr(buf + i, '\n', n - i);
            if (nl == NULL)
                return 0;
            i = (size_t)(nl - buf) + 1;
            continue;
        }
        while (i < n && (buf[i] == ' ' || buf[i] == '\t'))
            i++;
        if (buf[i] == '"')
            i++;
        if (n - i < 6 || memcmp(buf + i, "time_s", 6) != 0)
            return 0;
        char c = buf[i + 6];
        return c == ',' || c == '"' || c == '\r' || c == '\n' || c == ' ' || c == '\t' || c == '\0';
    }
    return 0;
}

/* Existence, type and size: the GB_ENOINPUT cases every reader shares. */
static int check_input(const char *path, off_t *size)
{
    struct stat st;
    if (path == NULL || path[0] == '\0')
        return gb_error_set(GB_ENOINPUT, "empty input path");
    if (stat(path, &st) != 0)
        return gb_error_set(GB_ENOINPUT, "cannot open '%s': %s", path, strerror(errno));
    if (S_ISDIR(st.st_mode))
        return gb_error_set(GB_ENOINPUT, "cannot open '%s': it is a folder", path);
    if (!S_ISREG(st.st_mode))
        return gb_error_set(GB_ENOINPUT, "cannot open '%s': not a regular file", path);
    FILE *fp = fopen(path, "rb");
    if (fp == NULL)
        return gb_error_set(GB_ENOINPUT, "cannot open '%s': %s", path, strerror(errno));
    fclose(fp);
    if (st.st_size == 0)
        return gb_error_set(GB_ENOINPUT, "cannot read '%s': the file is empty", path);
    *size = st.st_size;
    return GB_OK;
}

static int detect(const char *path, off_t size, gb_format *format)
{
    if (gb_io_looks_like_hdf5(path, size)) {
        *format = GB_FORMAT_HDF5;
        return GB_OK;
    }
    if (gb_io_looks_like_csv(path)) {
        *format = GB_FORMAT_CSV;
        return GB_OK;
    }
    SF_INFO info;
    memset(&info, 0, sizeof info);
    SNDFILE *sf = sf_open(path, SFM_READ, &info);
    if (sf != NULL) {
        sf_close(sf);
        *format = GB_FORMAT_SNDFILE;
        return GB_OK;
    }
    return gb_error_set(GB_ENOINPUT,
                        "cannot read '%s': not a recording (neither HDF5, nor CSV with a "
                        "'time_s' header, nor an audio format libsndfile reads)", path);
}

int gb_recording_detect(const char *path, gb_format *format)
{
    off_t size;
    int rc = check_input(path, &size);
    if (rc != GB_OK)
        return rc;
    if (format == NULL)
        return gb_error_set(GB_EINVAL, "no output for the format");
    return detect(path, size, format);
}

int gb_io_read_prepare(const char *path, const gb_read_options *opt, off_t *size, gb_format *format)
{
    if (check_input(path, size) != GB_OK)
        return gb_error_code();
    if (gb_io_selection_check(opt) != GB_OK)
        return gb_error_code();
    *format = opt ? opt->format : GB_FORMAT_AUTO;
    if (*format == GB_FORMAT_AUTO && detect(path, *size, format) != GB_OK)
        return gb_error_code();
    if (opt != NULL && opt->names != NULL && *format != GB_FORMAT_SNDFILE)
        return gb_error_set(GB_EINVAL, "channel names can only be given for audio files; '%s' is %s",
                            path, *format == GB_FORMAT_HDF5 ? "HDF5" : "CSV");
    return GB_OK;
}

gb_recording *gb_recording_read(const char *path, const gb_read_options *opt)
{
    off_t size;
    gb_format format = GB_FORMAT_AUTO;
    if (gb_io_read_prepare(path, opt, &size, &format) != GB_OK)
        return NULL;
    gb_recording *rec = NULL;
    switch (format) {
    case GB_FORMAT_HDF5: rec = gb_io_read_hdf5(path, size, opt); break;
    case GB_FORMAT_SNDFILE: rec = gb_io_read_sndfile(path, size, opt); break;
    case GB_FORMAT_CSV: rec = gb_io_read_csv(path, size, opt); break;
    default:
        gb_error_set(GB_EINVAL, "unknown input format %d", (int)format);
        return NULL;
    }
    gb_io_set_source_format(rec, format);
    return rec;
}

int gb_recording_write(const gb_recording *rec, const char *path, const gb_write_options *opt)
{
    if (rec == NULL)
        return gb_error_set(GB_EINVAL, "no recording to write");
    if (path == NULL || path[0] == '\0')
        return gb_error_set(GB_EINVAL, "empty output path");
    gb_format format = opt ? opt->format : GB_FORMAT_AUTO;
    int level = opt ? opt->deflate_level : -1;
    if (opt == NULL)
        level = 4;
    if (level == -1)
        level = 4;
    if (level < 0 || level > 9)
        return gb_error_set(GB_EINVAL, "deflate level %d is not in [0, 9] (or -1)", level);
    if (format == GB_FORMAT_AUTO) {
        size_t len = strlen(path);
        format = len >= 4 && strcasecmp(path + len - 4, ".csv") == 0 ? GB_FORMAT_CSV : GB_FORMAT_HDF5;
    }
    switch (format) {
    case GB_FORMAT_HDF5: return gb_io_write_hdf5(rec, path, opt ? opt->float32 : 0, level);
    case GB_FORMAT_CSV: return gb_io_write_csv(rec, path);
    case GB_FORMAT_SNDFILE:
        return gb_error_set(GB_EINVAL, "cannot write '%s': audio files are read-only here; "
                            "write HDF5 or CSV", path);
    default:
        return gb_error_set(GB_EINVAL, "unknown output format %d", (int)format);
    }
}
