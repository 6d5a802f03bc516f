/* The check-3 section of a validation's report.html (src/report/runup_report.c, not
 * installed): called by report_page.c when the campaign has run-up tests. */
#ifndef GB_RUNUP_REPORT_H
#define GB_RUNUP_REPORT_H

#include "gearbench/report.h"
#include "gearbench/validate.h"

/* A section "check3": per run-up test its verdict, the table of the order cuts, the
 * bench's and the model's order maps side by side and the cuts over speed. */
int gbr_runup_section(gb_report *r, const gb_validation *v);

#endif
