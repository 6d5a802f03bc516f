/* One line of an INI file for inih's reader (ini_line.h). */
#include "common/ini_line.h"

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
    return GB_INI_LINE;
}
