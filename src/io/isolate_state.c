/* src/io/isolate_state.c — whether this process is the isolated child (isolate.h). Its
 * own file: the checksum code asks it, and isolate.c, which calls the drivers, must not
 * be called by them. */
#include "isolate.h"

static int in_child;

int gb_io_isolated_child(void)
{
    return in_child;
}

void gb_io_set_isolated_child(void)
{
    in_child = 1;
}
