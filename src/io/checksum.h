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

/* CSV: the trailer line that ends a checksummed file (without its newline), and the
 * directive line near its top that says a trailer must follow. */
#define GB_IO_CSV_SUM_PREFIX "# gearbench-crc32 = "
#define GB_IO_CSV_SUM_DIRECTIVE "# checksum = crc32 of every byte before the last line"
/* Audio: the sidecar's last line, "# gearbench-crc32 audio=%08x bytes=%lld sidecar=%08x". */
#define GB_IO_AUDIO_SUM_PREFIX "# gearbench-crc32 "

#endif
