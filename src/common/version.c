/* gb_version: the version of the library a program runs with (gearbench/version.h, which
 * CMake generates from the project version). */
#include "gearbench/version.h"

const char *gb_version(void)
{
    return GB_VERSION_STRING;
}
