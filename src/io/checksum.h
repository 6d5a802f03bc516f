/* src/io/checksum.h — the CRC-32 that guards the CSV and audio files gearbench writes
 * (docs/io.md "Checksums and corruption"; not public). The CRC is zlib's and gzip's
 * (polynomial 0xEDB88320, reflected, initial and final XOR 0xFFFFFFFF), computed by
 * libdeflate (PCLMUL where the CPU has it, several GB/s). */
#ifndef GB_IO_CHECKSUM_H
#define GB_IO_CHECKSUM_H

#include <stddef.h>
#include <stdint.h>
#include <sys/types.h>

/* The CRC of p[n] continued from crc (0 to start); p may be NULL when n is 0. */
uint32_t gb_io_crc32(uint32_t crc, const void *p, size_t n);

/* The CRC of bytes [0, len) of the open file fd, read with pread (1 MiB at a time: the
 * file is never held), continued from 0. GB_OK, or GB_EIO naming `path`, or GB_EDATA
 * when the file ends before len ("truncated"). */
int gb_io_crc32_fd(int fd, off_t len, const char *path, uint32_t *crc);

/* The CRC of bytes [from, len) of fd, as gb_io_crc32_fd (GB_EDATA when the file ends
 * before len). */
int gb_io_crc32_range(int fd, off_t from, off_t len, const char *path, uint32_t *crc);

/* 8 lowercase hex digits at s (not terminated): 1 and *v, or 0 when they are not. */
int gb_io_hex32(const unsigned char *s, uint32_t *v);
/* v as 8 lowercase hex digits at out (no terminator). */
void gb_io_put_hex32(char *out, uint32_t v);

/* The CRC of bytes [from, to) of fd against the 8 hex digits at `digits`: GB_OK, or
 * GB_EDATA "checksum mismatch" naming `path` and `where` the sum was found ("header",
 * "last segment"), or the errors of gb_io_crc32_range. */
int gb_io_crc32_verify(int fd, off_t from, off_t to, const char *digits, const char *path,
                       const char *where);
/* The same against the value `want` (a sum stored as a number, MAT v4). */
int gb_io_crc32_verify_value(int fd, off_t from, off_t to, uint32_t want, const char *path,
                             const char *where);

/* MAT v5 (docs/io.md "MAT files"): the 116 bytes of header text start with this, then 8 hex
 * digits, the CRC-32 of every byte from 116 (subsystem offset, version, endian, every data
 * element) to the end; then GB_IO_MAT_SUM_TAIL and spaces. */
#define GB_IO_MAT_SUM_PREFIX "MATLAB 5.0 MAT-file, written by gearbench, gearbench-crc32 "
#define GB_IO_MAT_SUM_TAIL " of bytes 116 to the end"
int gb_io_mat_sum_header(char header[116], uint32_t crc);   /* the text, space-padded */
/* The check of a MAT v5 file's header text: GB_OK when it carries no gearbench-crc32 (or
 * when the CRC matches), GB_EDATA on a mismatch. head[n] the file's first bytes, size
 * its length. */
int gb_io_mat_sum_check(const char *path, off_t size, const unsigned char *head, size_t n);

/* MAT v4 (docs/io.md "MAT files", its checksum): no header text, so two variables. The
 * first, GB_IO_MAT4_SUM_ANNOUNCE, a 1 x k text matrix holding GB_IO_MAT4_SUM_TEXT, says a
 * checksum follows; the last, GB_IO_MAT4_SUM_NAME, a 1 x 1 double, is the CRC-32 of every
 * byte before it (the announcement included). Both little-endian, as the writer's file. */
#define GB_IO_MAT4_SUM_ANNOUNCE "gearbench_checksum"
#define GB_IO_MAT4_SUM_TEXT "crc32 of every byte before the last variable, gearbench_crc32"
#define GB_IO_MAT4_SUM_NAME "gearbench_crc32"
#define GB_IO_MAT4_SUM_BYTES 44   /* the trailer: 20-byte header, the name and NUL, a double */
/* The announcement's bytes at out (room for 128): their count. */
size_t gb_io_mat4_sum_announce(unsigned char *out);
/* The trailer's 44 bytes for `crc`. */
void gb_io_mat4_sum_trailer(unsigned char out[GB_IO_MAT4_SUM_BYTES], uint32_t crc);
/* The check of a MAT v4 file: GB_OK when it neither starts with the announcement nor ends
 * with a trailer (another writer's file, read as before) or when the trailer's CRC matches
 * the bytes before it; GB_EDATA naming `path` on a mismatch, or when a file that announces
 * a checksum does not end with its trailer (cut, or the trailer damaged). head[n] the
 * file's first bytes, size its length. */
int gb_io_mat4_sum_check(const char *path, off_t size, const unsigned char *head, size_t n);

/* CSV: the trailer line that ends a checksummed file (without its newline), and the
 * directive line near its top that says a trailer must follow. */
#define GB_IO_CSV_SUM_PREFIX "# gearbench-crc32 = "
#define GB_IO_CSV_SUM_DIRECTIVE "# checksum = crc32 of every byte before the last line"
/* Audio: the sidecar's last line, "# gearbench-crc32 audio=%08x bytes=%lld sidecar=%08x". */
#define GB_IO_AUDIO_SUM_PREFIX "# gearbench-crc32 "

#endif
