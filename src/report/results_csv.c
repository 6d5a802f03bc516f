/* The numbers of results.json as CSV tables for spreadsheets (docs/validate.md):
 * tests.csv (per-test metrics), check2.csv (every point of every check-2 series),
 * trends.csv (the trend metrics per series and pair), te_tsa.csv (the normalised TE of
 * every test over one worm revolution, as plotted). Empty field = not a number. */
#include "gearbench/results.h"
#include "gearbench/error.h"
#include "gearbench/output.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static void num(FILE *f, double x)
{
    if (isfinite(x))
        fprintf(f, ",%.12g", x);
    else
        fputs(",", f);
}

static void pass(FILE *f, int p)
{
    fputs(p < 0 ? "," : p ? ",pass" : ",fail", f);
}

/* a name as a CSV field: quoted when it holds a comma, quote or line break */
static void field(FILE *f, const char *s, int first)
{
    if (!first)
        fputc(',', f);
    if (strpbrk(s, ",\"\r\n") == NULL) {
        fputs(s, f);
        return;
    }
    fputc('"', f);
    for (const char *p = s; *p; p++) {
        if (*p == '"')
            fputc('"', f);
        fputc(*p, f);
    }
    fputc('"', f);
}

static int open_csv(const char *dir, const char *name, gb_atomic_file **af)
{
    char path[GB_PATH_MAX];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    *af = gb_atomic_open(path);
    return *af ? GB_OK : gb_error_code();
}

static int write_tests(const gb_validation *v, const char *dir)
{
    const gb_campaign *c = v->campaign;
    gb_atomic_file *af;
    if (open_csv(dir, "tests.csv", &af) != GB_OK)
        return gb_error_code();
    FILE *f = gb_atomic_stream(af);
    fputs("test,worm_speed_rpm,gear_torque_Nm,pass,exp_mean_rpm,num_mean_rpm,exp_revolutions,"
          "num_revolutions,exp_worm_missing_pulses,exp_worm_extra_pulses,exp_gear_missing_pulses,"
          "exp_gear_extra_pulses,te_correlation,te_nrmse,te_shift_deg,te_correlation_pass,"
          "te_nrmse_pass,te_magnitude_ratio,te_magnitude_pass,te_index_exp_m,te_index_num_m,speed_pass,"
          "recorded_torque_Nm,torque_pass", f);
    for (size_t k = 0; k < c->n_pairs; k++) {
        const char *b = c->pairs[k].bench;
        fprintf(f, ",%s_index_exp,%s_index_num,%s_correlation,%s_nrmse,%s_shift_deg,%s_shape_pass", b,
                b, b, b, b, b);
    }
    fputc('\n', f);
    for (size_t i = 0; i < v->n_tests; i++) {
        const gb_test_result *t = &v->tests[i];
        const gb_pulse_report *rw = gb_tach_report(t->exp.chain->tach);
        const gb_pulse_report *rg = gb_tach_report(t->exp.gear_tach);
        field(f, t->test->name, 1);
        num(f, t->test->worm_speed_rpm);
        num(f, t->test->gear_torque_Nm);
        pass(f, t->pass);
        num(f, t->exp.chain->mean_rpm);
        num(f, t->num.chain->mean_rpm);
        fprintf(f, ",%zu,%zu,%zu,%zu,%zu,%zu", t->exp.chain->revolutions, t->num.chain->revolutions,
                rw->missing, rw->extra, rg->missing, rg->extra);
        num(f, t->te.correlation);
        num(f, t->te.nrmse);
        num(f, t->te.shift_deg);
        pass(f, t->te_correlation_pass);
        pass(f, t->te_nrmse_pass);
        num(f, t->te_magnitude_ratio);
        pass(f, t->te_magnitude_pass);
        num(f, t->exp.te_index);
        num(f, t->num.te_index);
        pass(f, t->speed_pass);
        num(f, t->recorded_torque_Nm);
        pass(f, t->torque_pass);
        for (size_t k = 0; k < c->n_pairs; k++) {
            const gb_pair_result *p = &t->pairs[k];
            num(f, p->index_exp);
            num(f, p->index_num);
            num(f, p->shape.correlation);
            num(f, p->shape.nrmse);
            num(f, p->shape.shift_deg);
            pass(f, p->shape_pass);
        }
        fputc('\n', f);
    }
    return gb_atomic_commit(af);
}

static int write_check2(const gb_validation *v, const char *dir)
{
    const gb_campaign *c = v->campaign;
    gb_atomic_file *af;
    if (open_csv(dir, "check2.csv", &af) != GB_OK)
        return gb_error_code();
    FILE *f = gb_atomic_stream(af);
    fputs("series,over,fixed_value,test,worm_speed_rpm,gear_torque_Nm,bench_channel,model_channel,"
          "index_exp,index_num,exp_normalised,num_normalised\n", f);
    for (size_t s = 0; s < v->n_series; s++) {
        const gb_series_result *sr = &v->series[s];
        for (size_t k = 0; k < c->n_pairs; k++) {
            const gb_series_pair *sp = &sr->pairs[k];
            for (size_t i = 0; i < sr->n; i++) {
                const gb_campaign_test *t = v->tests[sr->tests[i]].test;
                fprintf(f, "%zu,%s", s + 1, sr->kind == GB_SERIES_SPEED ? "speed" : "torque");
                num(f, sr->fixed);
                field(f, t->name, 0);
                num(f, t->worm_speed_rpm);
                num(f, t->gear_torque_Nm);
                field(f, c->pairs[k].bench, 0);
                field(f, c->pairs[k].model, 0);
                num(f, sp->exp[i]);
                num(f, sp->num[i]);
                num(f, sp->exp_n[i]);
                num(f, sp->num_n[i]);
                fputc('\n', f);
            }
        }
    }
    return gb_atomic_commit(af);
}

static int write_trends(const gb_validation *v, const char *dir)
{
    const gb_campaign *c = v->campaign;
    gb_atomic_file *af;
    if (open_csv(dir, "trends.csv", &af) != GB_OK)
        return gb_error_code();
    FILE *f = gb_atomic_stream(af);
    fputs("series,over,fixed_value,points,bench_channel,model_channel,agreement,max_difference,"
          "exp_rising,num_rising,agreement_pass,difference_pass,pass\n", f);
    for (size_t s = 0; s < v->n_series; s++) {
        const gb_series_result *sr = &v->series[s];
        for (size_t k = 0; k < c->n_pairs; k++) {
            const gb_series_pair *sp = &sr->pairs[k];
            fprintf(f, "%zu,%s", s + 1, sr->kind == GB_SERIES_SPEED ? "speed" : "torque");
            num(f, sr->fixed);
            fprintf(f, ",%zu", sr->n);
            field(f, c->pairs[k].bench, 0);
            field(f, c->pairs[k].model, 0);
            num(f, sp->trend.agreement);
            num(f, sp->trend.max_difference);
            fprintf(f, ",%d,%d", sp->trend.exp_rising, sp->trend.num_rising);
            pass(f, sp->agreement_pass);
            pass(f, sp->difference_pass);
            pass(f, sp->pass);
            fputc('\n', f);
        }
    }
    return gb_atomic_commit(af);
}

static int write_te(const gb_validation *v, const char *dir)
{
    gb_atomic_file *af;
    if (open_csv(dir, "te_tsa.csv", &af) != GB_OK)
        return gb_error_code();
    FILE *f = gb_atomic_stream(af);
    const size_t S = v->samples_per_rev;
    fputs("worm_angle_deg", f);
    for (size_t i = 0; i < v->n_tests; i++) {
        char name[300];
        snprintf(name, sizeof name, "%s_exp", v->tests[i].test->name);
        field(f, name, 0);
        snprintf(name, sizeof name, "%s_num_aligned", v->tests[i].test->name);
        field(f, name, 0);
    }
    fputc('\n', f);
    for (size_t j = 0; j < S; j++) {
        fprintf(f, "%.12g", 360.0 * (double)j / (double)S);
        for (size_t i = 0; i < v->n_tests; i++) {
            num(f, v->tests[i].te_exp_n[j]);
            num(f, v->tests[i].te_num_n[j]);
        }
        fputc('\n', f);
    }
    return gb_atomic_commit(af);
}

int gb_validation_write_csv(const gb_validation *v, const char *dir)
{
    if (v == NULL || dir == NULL)
        return gb_error_set(GB_EINVAL, "validation csv: NULL argument");
    int rc = write_tests(v, dir);
    if (rc == GB_OK)
        rc = write_check2(v, dir);
    if (rc == GB_OK)
        rc = write_trends(v, dir);
    if (rc == GB_OK)
        rc = write_te(v, dir);
    return rc;
}
