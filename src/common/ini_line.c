/* One line of an INI file for inih's reader (ini_line.h). */
#include "common/ini_line.h"
#include "common/utf8.h"

#include <string.h>

gb_ini_line gb_ini_read_line(FILE *f, char *str, int num)
{
    int n = 0, ch = EOF;
    while (n < num - 1 && (ch = getc(f)) != EOF) {
        str[n++] = (char)ch;
        if (ch == '\n')
            break;
    }
    str[n] = '\0';
    if (n == 0)
        return GB_INI_END;
    if (memchr(str, '\0', (size_t)n) != NULL)
        return GB_INI_NUL;
    if (str[n - 1] != '\n' && n == num - 1 && getc(f) != EOF)
        return GB_INI_TOO_LONG;
    /* a whole-line comment never reaches a value: any bytes there */
    size_t lead = strspn(str, " \t");
    if (str[lead] != ';' && str[lead] != '#' && gb_utf8_invalid(str, (size_t)n) < (size_t)n)
        return GB_INI_NOT_UTF8;
    return GB_INI_LINE;
}

void gb_ini_not_utf8_message(const char *str, char *msg, size_t n)
{
    const size_t at = gb_utf8_invalid(str, strlen(str));
    snprintf(msg, n, "not UTF-8 text (byte 0x%02X at column %zu): save the file as UTF-8",
             (unsigned)(unsigned char)str[at], at + 1);
}
