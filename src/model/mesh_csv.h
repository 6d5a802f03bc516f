/* Private to src/model: the small strict CSV reader shared by the surface loader and
 * the FE reduction (docs/model.md, "Surface file" and "Mesh stiffness from FE").
 * Blank lines and lines starting with '#' are skipped; CRLF is accepted. */
#ifndef GB_MODEL_MESH_CSV_H
#define GB_MODEL_MESH_CSV_H

#include <stddef.h>
#include <stdio.h>

/* The longest line accepted (bytes before the '\n'): a mesh row is below 300. */
#define GB_MESH_CSV_LINE_MAX 65536
/* The most data rows a surface or FE file may have (a 2000 x 1000 grid; the shipped
 * surface has 768), so that an endless stream of valid rows is refused in bounded
 * memory (64 MB of rows). */
#define GB_MESH_CSV_ROWS_MAX 2000000

typedef struct gb_mesh_csv {
    FILE *fp;
    const char *path;  /* borrowed, for messages */
    char *line;        /* current line, trailing CR/LF/blanks removed */
    size_t cap;
    size_t lineno;     /* 1-based number of the current line in the file */
} gb_mesh_csv;

/* Open for reading: GB_ENOINPUT (with message) if it cannot be opened or is a folder. */
int gb_mesh_csv_open(gb_mesh_csv *r, const char *path);
void gb_mesh_csv_close(gb_mesh_csv *r);
/* The next data line in r->line: 1, 0 at end of file, GB_EIO / GB_ENOMEM, or GB_EDATA for
 * a line longer than GB_MESH_CSV_LINE_MAX or holding a NUL byte (message set). */
int gb_mesh_csv_next(gb_mesh_csv *r);
/* Is r->line exactly the comma-separated `names` (blanks around names and a UTF-8
 * BOM tolerated)? GB_OK or GB_EDATA naming the line and the expected header. */
int gb_mesh_csv_header(const gb_mesh_csv *r, const char *const *names, size_t n);
/* Parse exactly n numeric fields of r->line into out: GB_OK or GB_EDATA naming the
 * line and the field (non-numeric, NaN/Inf, too few or too many fields). */
int gb_mesh_csv_numbers(const gb_mesh_csv *r, const char *const *names, double *out, size_t n);

/* The pitch positions of a grid, sorted, distinct, in [0, 1] (1 is 0 one pitch later
 * and is folded onto it) must describe a whole pitch: at least 2 positions, none
 * closer than 1e-6 of a pitch to the next, and the gap from the last back to the first
 * (through p = 1) at most 1.5 times the largest gap between neighbours, else the file
 * stops short of the pitch (a file cut at a position boundary reads as a rectangular
 * grid). GB_OK or GB_EDATA naming `path` and what was found. */
int gb_mesh_check_pitch_cover(const char *path, const double *pos, size_t n);

#endif
