/* The work distributor's shared pieces (gearbench/distribute.h, docs/mpi.md): the blocks
 * of n slots over the ranks (every slot once, in order, sizes differing by at most one,
 * the larger first), the serial distributor's gather (a no-op that keeps the buffer), and
 * the agreement on a status through a stand-in for three ranks whose gather fills in the
 * other ranks' slots: the lowest failing rank's code and message win, prefixed with its
 * rank, on every rank. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "test_support.h"
#include "gearbench/distribute.h"
#include "gearbench/error.h"

#include <stdio.h>
#include <string.h>

static void blocks_cover_in_order(void **state)
{
    (void)state;
    for (int size = 1; size <= 5; size++)
        for (size_t n = 0; n <= 13; n++) {
            size_t counts[5], at = 0;
            for (int r = 0; r < size; r++) {
                gb_distributor d = *gb_distributor_serial();
                d.rank = r;
                d.size = size;
                size_t first = 999;
                gb_distributor_blocks(&d, n, counts, &first);
                assert_int_equal(first, at);   /* this rank's block follows the ones before */
                at += counts[r];
                assert_true(counts[r] == n / (size_t)size || counts[r] == n / (size_t)size + 1);
                if (r > 0)
                    assert_true(counts[r] <= counts[r - 1]);
            }
            assert_int_equal(at, n);
        }
    size_t c[1], f = 7;
    gb_distributor_blocks(NULL, 9, c, &f);   /* NULL: the serial one */
    assert_int_equal(c[0], 9);
    assert_int_equal(f, 0);
}

static void serial_gather_keeps_the_buffer(void **state)
{
    (void)state;
    const gb_distributor *d = gb_distributor_serial();
    assert_int_equal(d->rank, 0);
    assert_int_equal(d->size, 1);
    double buf[3] = {1.5, -2.0, 3.25};
    size_t counts[1] = {3};
    assert_int_equal(d->allgather(d->ctx, buf, sizeof buf[0], counts), GB_OK);
    assert_true(buf[0] == 1.5 && buf[1] == -2.0 && buf[2] == 3.25);
    assert_int_equal(gb_distributor_agree(d, GB_OK), GB_OK);
    gb_error_set(GB_EDATA, "mine");
    assert_int_equal(gb_distributor_agree(d, GB_EDATA), GB_EDATA);
    assert_string_equal(gb_error_message(), "mine");
}

/* three ranks in one process: the "other" ranks' statuses are preset, the gather writes
 * them into their slots (the first int of each slot is its code, then its message) */
typedef struct fake { int codes[3]; const char *msgs[3]; } fake;

static int fake_allgather(void *ctx, void *buf, size_t slot_bytes, const size_t *counts)
{
    fake *f = ctx;
    for (int r = 0; r < 3; r++) {
        assert_int_equal(counts[r], 1);
        if (f->msgs[r] == NULL)
            continue;   /* this rank's own slot */
        unsigned char *slot = (unsigned char *)buf + (size_t)r * slot_bytes;
        memcpy(slot, &f->codes[r], sizeof(int));
        snprintf((char *)slot + sizeof(int), slot_bytes - sizeof(int), "%s", f->msgs[r]);
    }
    return GB_OK;
}

static void fake_abort(void *ctx, int code)
{
    fail_msg("abort %d", code);
}

static void agree_takes_the_lowest_failing_rank(void **state)
{
    (void)state;
    fake f = { {GB_OK, GB_ENOINPUT, GB_EDATA}, {"", "cannot open 'x.ini'", "bad"} };
    gb_distributor d = { .rank = 0, .size = 3, .ctx = &f, .allgather = fake_allgather,
                         .abort = fake_abort };
    f.msgs[0] = NULL;
    assert_int_equal(gb_distributor_agree(&d, GB_OK), GB_ENOINPUT);
    assert_string_equal(gb_error_message(), "rank 1: cannot open 'x.ini'");
    /* rank 0's own failure comes first, without a prefix */
    gb_error_set(GB_ECANTCREAT, "cannot create 'out'");
    assert_int_equal(gb_distributor_agree(&d, GB_ECANTCREAT), GB_ECANTCREAT);
    assert_string_equal(gb_error_message(), "cannot create 'out'");
    /* every rank fine */
    f.codes[1] = f.codes[2] = GB_OK;
    assert_int_equal(gb_distributor_agree(&d, GB_OK), GB_OK);
    /* seen from rank 2 */
    fake g = { {GB_ECANCELLED, GB_OK, GB_OK}, {"cancelled", "", NULL} };
    gb_distributor e = { .rank = 2, .size = 3, .ctx = &g, .allgather = fake_allgather,
                         .abort = fake_abort };
    assert_int_equal(gb_distributor_agree(&e, GB_OK), GB_ECANCELLED);
    assert_string_equal(gb_error_message(), "cancelled");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(blocks_cover_in_order),
        cmocka_unit_test(serial_gather_keeps_the_buffer),
        cmocka_unit_test(agree_takes_the_lowest_failing_rank),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
