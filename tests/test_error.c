/* Every error code has a message and a sysexits code; messages are per thread. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "test_support.h"
#include "gearbench/error.h"
#include "gearbench/output.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static void every_code_has_a_message(void **state)
{
    (void)state;
    for (int c = GB_ECANCELLED; c <= GB_OK; c++) {
        assert_non_null(gb_strerror(c));
        assert_string_not_equal(gb_strerror(c), "unknown error");
        assert_true(gb_exit_code(c) >= 0);
    }
    assert_string_equal(gb_strerror(-999), "unknown error");
    assert_int_equal(gb_exit_code(GB_EINVAL), 64);
    assert_int_equal(gb_exit_code(GB_EDATA), 65);
    assert_int_equal(gb_exit_code(GB_ENOINPUT), 66);
    assert_int_equal(gb_exit_code(GB_ECANTCREAT), 73);
    assert_int_equal(gb_exit_code(GB_EIO), 74);
    assert_int_equal(gb_exit_code(GB_ECONFIG), 78);
    assert_int_equal(gb_exit_code(GB_ECHECK), 1);
    assert_int_equal(gb_exit_code(GB_EBUSY), 75);
    assert_int_equal(gb_exit_code(GB_ECANCELLED), 130);
    assert_string_equal(gb_strerror(GB_ECANCELLED), "cancelled");
}

static void set_and_prefix(void **state)
{
    (void)state;
    gb_error_clear();
    assert_string_equal(gb_error_message(), "");
    assert_int_equal(gb_error_set(GB_EDATA, "channel '%s' has NaN", "a"), GB_EDATA);
    assert_int_equal(gb_error_code(), GB_EDATA);
    gb_error_prefix("reading '%s': ", "x.h5");
    assert_string_equal(gb_error_message(), "reading 'x.h5': channel 'a' has NaN");
}

/* the last message wrapped in a new one: the argument is the buffer being written */
static void set_may_wrap_the_last_message(void **state)
{
    (void)state;
    gb_error_set(GB_EDATA, "sample rate %g Hz is not positive", -1.0);
    assert_int_equal(gb_error_set(GB_ECONFIG, "reading '%s': %s", "a.h5", gb_error_message()),
                     GB_ECONFIG);
    assert_string_equal(gb_error_message(), "reading 'a.h5': sample rate -1 Hz is not positive");
}

static void atomic_file_commits_or_leaves_nothing(void **state)
{
    (void)state;
    char *dir = gb_test_tmpdir();
    assert_non_null(dir);
    const char *path = gb_test_path(dir, "out.txt");
    gb_atomic_file *f = gb_atomic_open(path);
    assert_non_null(f);
    fputs("hello\n", gb_atomic_stream(f));
    struct stat st;
    assert_int_not_equal(stat(path, &st), 0); /* not there before commit */
    assert_int_equal(gb_atomic_commit(f), GB_OK);
    assert_int_equal(stat(path, &st), 0);
    assert_int_equal((int)st.st_size, 6);

    f = gb_atomic_open(path);
    fputs("half", gb_atomic_stream(f));
    gb_atomic_abort(f);
    assert_int_equal(stat(path, &st), 0);
    assert_int_equal((int)st.st_size, 6); /* the old file survives */

    assert_null(gb_atomic_open(gb_test_path(dir, "no/such/dir/x")));
    assert_int_equal(gb_error_code(), GB_ECANTCREAT);
    assert_int_equal(gb_mkdir_p(gb_test_path(dir, "a/b/c")), GB_OK);
    gb_test_rmtree(dir);
    free(dir);
}

/* Only a regular file is ever replaced; the new file keeps the old one's mode, and a
 * new file gets 0666 less the umask; a refusal leaves no temporary file behind. */
static void atomic_file_replaces_only_regular_files(void **state)
{
    (void)state;
    char *dir = gb_test_tmpdir();
    assert_non_null(dir);
    char target[4096], link[4096], fifo[4096];
    snprintf(target, sizeof target, "%s", gb_test_path(dir, "target.txt"));
    snprintf(link, sizeof link, "%s", gb_test_path(dir, "link.txt"));
    snprintf(fifo, sizeof fifo, "%s", gb_test_path(dir, "fifo"));
    FILE *fp = fopen(target, "w");
    assert_non_null(fp);
    fputs("old\n", fp);
    fclose(fp);
    assert_int_equal(symlink(target, link), 0);
    assert_int_equal(mkfifo(fifo, 0600), 0);
    const char *refused[] = { link, fifo, dir, "/dev/null" };
    const char *what[] = { "a symbolic link", "a FIFO", "a folder", "a device" };
    for (size_t i = 0; i < 4; i++) {
        assert_null(gb_atomic_open(refused[i]));
        assert_int_equal(gb_error_code(), GB_ECANTCREAT);
        assert_non_null(strstr(gb_error_message(), what[i]));
    }
    struct stat st;
    assert_int_equal(stat(target, &st), 0);
    assert_int_equal((int)st.st_size, 4);   /* the link's target untouched */

    /* a 0600 file rewritten stays 0600 */
    assert_int_equal(chmod(target, 0600), 0);
    gb_atomic_file *f = gb_atomic_open(target);
    assert_non_null(f);
    fputs("new file\n", gb_atomic_stream(f));
    assert_int_equal(gb_atomic_commit(f), GB_OK);
    assert_int_equal(stat(target, &st), 0);
    assert_int_equal(st.st_mode & 0777, 0600);
    assert_int_equal((int)st.st_size, 9);

    /* a new file: 0666 less the process's umask (read once, at the first open) */
    mode_t old = umask(022);
    umask(old);
    f = gb_atomic_open(gb_test_path(dir, "fresh.txt"));
    assert_non_null(f);
    assert_int_equal(gb_atomic_commit(f), GB_OK);
    assert_int_equal(stat(gb_test_path(dir, "fresh.txt"), &st), 0);
    assert_int_equal(st.st_mode & 0777, 0666 & ~old);
    gb_test_rmtree(dir);
    free(dir);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(every_code_has_a_message),
        cmocka_unit_test(set_and_prefix),
        cmocka_unit_test(set_may_wrap_the_last_message),
        cmocka_unit_test(atomic_file_commits_or_leaves_nothing),
        cmocka_unit_test(atomic_file_replaces_only_regular_files),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
