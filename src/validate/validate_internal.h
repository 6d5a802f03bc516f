/* Shared by the files of src/validate (not installed): the pieces of a validation run
 * that live in separate files, and small helpers. */
#ifndef GB_VALIDATE_INTERNAL_H
#define GB_VALIDATE_INTERNAL_H

#include "gearbench/validate.h"

/* monotonic wall clock, s */
double gb_validate_now(void);
/* 1 pass, 0 fail (also for a NaN value), -1 not judged (NaN tolerance) */
int gb_validate_judge_min(double value, double min);
int gb_validate_judge_max(double value, double max);
/* check 2: v->series from v->tests (series.c) */
int gb_validate_series(gb_validation *v);
void gb_validate_series_free(gb_validation *v);
/* the paper's findings (findings.c) */
int gb_validate_findings(gb_validation *v);
/* v->checks, v->failed, v->pass */
void gb_validate_count_checks(gb_validation *v);

#endif
