/* src/common/utf8.h — UTF-8 validity for text that comes from files (not public): the
 * INI readers refuse a line that is not UTF-8, and JSON text of names and paths that are
 * not is written with each stray byte read as Latin-1 (docs/io.md "Text encodings"). */
#ifndef GB_COMMON_UTF8_H
#define GB_COMMON_UTF8_H

#include <stddef.h>

/* The offset of the first byte of s[0..n) that does not start or continue a well-formed
 * UTF-8 sequence (RFC 3629: no overlong forms, no surrogates, nothing above U+10FFFF),
 * or n when all of it is UTF-8. */
size_t gb_utf8_invalid(const char *s, size_t n);

/* A copy of the NUL-terminated s, malloc'ed, in which every well-formed UTF-8 sequence
 * is kept and every other byte b becomes the UTF-8 of U+00bb (Latin-1's character for
 * it); NULL when out of memory. */
char *gb_utf8_from_latin1_strays(const char *s);

#endif
