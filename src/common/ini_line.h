/* src/common/ini_line.h — one line of an INI file for inih's reader (ini_parse_stream),
 * shared by the parameter file and the campaign parsers (not public). */
#ifndef GB_COMMON_INI_LINE_H
#define GB_COMMON_INI_LINE_H

#include <stdio.h>

typedef enum gb_ini_line {
    GB_INI_LINE = 0,      /* str holds the line (with its '\n' when it had one) */
    GB_INI_END = 1,       /* end of file: nothing read */
    GB_INI_NUL = 2,       /* the line holds a NUL byte (not a text file) */
    GB_INI_TOO_LONG = 3,  /* the line does not fit str[num] (more than num - 2 characters) */
    GB_INI_NOT_UTF8 = 4   /* the line is not UTF-8 text (common/utf8.h): str holds it */
} gb_ini_line;

/* fgets with a NUL and a UTF-8 check: a NUL byte would hide the rest of the line from inih (and
 * /dev/zero would be an endless run of empty lines); a line longer than inih's buffer is
 * refused instead of split. Reads at most num - 1 bytes, and one more to tell a line of
 * exactly num - 2 characters without its '\n' from a longer one. A line that is not UTF-8
 * (a file saved as Latin-1 or Windows-1252) is refused: its values would reach JSON and
 * the report as other characters than the ones written; a whole-line comment (first
 * non-blank ';' or '#') may hold any bytes. */
gb_ini_line gb_ini_read_line(FILE *f, char *str, int num);
/* What is wrong with a GB_INI_NOT_UTF8 line, for "FILE:LINE: ..." messages: "not UTF-8
 * text (byte 0xB0 at column 30): save the file as UTF-8". */
void gb_ini_not_utf8_message(const char *str, char *msg, size_t n);

#endif
