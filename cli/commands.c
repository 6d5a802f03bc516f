/* The command table. It is generated at configure time from the cli/cmd_*.c file
 * names (one subcommand per file), so adding a subcommand is adding its file. */
#include "cli.h"

#include <string.h>

#define GB_COMMAND(n) extern const gb_command gb_cmd_##n;
#include "cli_commands.inc"
#undef GB_COMMAND

#define GB_COMMAND(n) &gb_cmd_##n,
const gb_command *const gb_commands[] = {
#include "cli_commands.inc"
    NULL
};
#undef GB_COMMAND

const size_t gb_command_count = sizeof gb_commands / sizeof gb_commands[0] - 1;

const gb_command *cli_find_command(const char *name)
{
    for (size_t i = 0; i < gb_command_count; i++)
        if (strcmp(gb_commands[i]->name, name) == 0)
            return gb_commands[i];
    return NULL;
}
