/* src/io/mat_subsystem.h — MATLAB timetables from a MAT v5 file's subsystem (not public).
 *
 * MATLAB saves objects (table, timetable, string, ...) as an opaque reference in the
 * variable and their properties in the file's subsystem: a uint8 variable whose bytes
 * are a MAT v5 stream (4 bytes version and byte order, 4 of padding, then elements)
 * holding a struct with field MCOS, an opaque FileWrapper__ object whose content is a
 * cell array of every object's property values. A timetable's properties are a 1x1
 * struct among those cells with fields varNames (a cell of char rows), data (a cell of
 * numeric columns of one length) and rowTimes; its row times, when MATLAB stored them
 * as a vector (a duration's milliseconds), are the double vector of the table's length
 * that comes last before that struct among the cells. This layout is MATLAB's own and
 * undocumented; docs/io.md says what is read and on which files it was checked. */
#ifndef GB_MAT_SUBSYSTEM_H
#define GB_MAT_SUBSYSTEM_H

#include <stddef.h>

typedef struct gb_mat_table {
    size_t n_vars, rows;
    char **names;          /* [n_vars], non-empty */
    char **units;          /* [n_vars], "" when none */
    double **data;         /* [n_vars][rows] */
    double step_s;         /* the row times' uniform step (s), 0 when not found or not uniform */
} gb_mat_table;

/* The timetables of the subsystem bytes ws[n] (the uint8 variable's data). Every
 * length, count and nesting is checked against the bytes (a corrupt stream is GB_EDATA,
 * never a read outside them); compressed elements inside are inflated with zlib, at
 * most `max_inflated` bytes in all. *tables (malloc'd; gb_mat_tables_free) and *count:
 * 0 tables when the subsystem holds none. */
int gb_mat_timetables(const unsigned char *ws, size_t n, size_t max_inflated, gb_mat_table **tables,
                      size_t *count);
void gb_mat_tables_free(gb_mat_table *tables, size_t count);

#endif
