/* gb_data_dir, gb_data_path: the shipped data found at run time, relative to the installed
 * library or executable first, so that a relocated install prefix and the build tree work
 * without a source path compiled in (the order: include/gearbench/data.h,
 * docs/library.md "Data lookup"). */
#include "gearbench/data.h"
#include "gearbench/error.h"

#include "gb_install_dirs.h"

#include <dlfcn.h>
#include <errno.h>
#include <limits.h>
#include <link.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

enum { MAX_CAND = 5, CAND_MAX = PATH_MAX + 64 };

typedef struct cand_list {
    char dir[MAX_CAND][CAND_MAX];
    size_t n;
    int from_env;   /* dir[0] is $GEARBENCH_DATA_DIR, the only candidate */
} cand_list;

/* an object of this library: dladdr finds the file that holds it */
static const char anchor_object = 0;

/* "/a/b/../share" -> "/a/share", in place: lexically, which is exact on a canonical base
 * (no symbolic links), so that the messages name folders as they are. */
static void drop_dotdot(char *p)
{
    char *seg;
    while ((seg = strstr(p, "/../")) != NULL || ((seg = strstr(p, "/..")) != NULL && seg[3] == '\0')) {
        char *prev = seg;
        while (prev > p && prev[-1] != '/')
            prev--;
        if (prev == p) /* "/.." at the root, or a relative start: leave it */
            return;
        memmove(prev - 1, seg + 3, strlen(seg + 3) + 1);
        if (p[0] == '\0')
            strcpy(p, "/");
    }
}

static void add(cand_list *c, const char *base, const char *rel)
{
    if (c->n >= MAX_CAND)
        return;
    char *d = c->dir[c->n];
    int len = rel != NULL ? snprintf(d, CAND_MAX, "%s/%s", base, rel)
                          : snprintf(d, CAND_MAX, "%s", base);
    if (len < 0 || len >= CAND_MAX)
        return;
    drop_dotdot(d);
    for (size_t i = 0; i < c->n; i++)
        if (strcmp(c->dir[i], d) == 0)
            return;
    c->n++;
}

/* The canonical folder of `file` into dir[PATH_MAX]; 0 when it cannot be resolved. */
static int folder_of(const char *file, char *dir)
{
    if (file == NULL || file[0] == '\0' || realpath(file, dir) == NULL)
        return 0;
    char *slash = strrchr(dir, '/');
    if (slash == NULL)
        return 0;
    if (slash == dir)
        slash[1] = '\0';
    else
        *slash = '\0';
    return 1;
}

static void candidates(cand_list *c)
{
    c->n = 0;
    c->from_env = 0;
    const char *env = getenv("GEARBENCH_DATA_DIR");
    if (env != NULL && env[0] != '\0') {
        add(c, env, NULL);
        c->from_env = c->n == 1;
        if (c->from_env)
            return;
    }
    char dir[PATH_MAX];
    /* The shared library: its link map names the file it was loaded from. In a static
     * link the object is in the executable, whose link-map name is empty. */
    Dl_info info;
    struct link_map *map = NULL;
    if (dladdr1(&anchor_object, &info, (void **)&map, RTLD_DL_LINKMAP) != 0 && map != NULL &&
        map->l_name != NULL && folder_of(map->l_name, dir)) {
        add(c, dir, GB_DATADIR_FROM_LIBDIR);
        add(c, dir, "share/gearbench");
    }
    if (folder_of("/proc/self/exe", dir)) {
        add(c, dir, GB_DATADIR_FROM_BINDIR);
        add(c, dir, "share/gearbench");
    }
    add(c, GB_INSTALL_DATADIR, NULL);
}

static int is_dir(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 && S_ISDIR(st.st_mode);
}

static int copy_out(const char *s, char *buf, size_t n)
{
    if (strlen(s) >= n)
        return gb_error_set(GB_EINVAL, "buffer of %zu bytes too small for '%s'", n, s);
    memcpy(buf, s, strlen(s) + 1);
    return GB_OK;
}

/* "'a', 'b' and 'c'" for the messages */
static void list_tried(const cand_list *c, char *out, size_t n)
{
    out[0] = '\0';
    for (size_t i = 0; i < c->n; i++) {
        size_t len = strlen(out);
        snprintf(out + len, n - len, "%s'%s'", i == 0 ? "" : i + 1 == c->n ? " and " : ", ",
                 c->dir[i]);
    }
}

int gb_data_dir(char *buf, size_t n)
{
    if (buf == NULL || n == 0)
        return gb_error_set(GB_EINVAL, "gb_data_dir: no buffer");
    cand_list c;
    candidates(&c);
    char real[PATH_MAX];
    for (size_t i = 0; i < c.n; i++)
        if (is_dir(c.dir[i]) && realpath(c.dir[i], real) != NULL)
            return copy_out(real, buf, n);
    if (c.from_env) {
        struct stat st;
        return gb_error_set(GB_ENOINPUT, "GEARBENCH_DATA_DIR '%s' is not a folder: %s", c.dir[0],
                            stat(c.dir[0], &st) != 0 ? strerror(errno) : strerror(ENOTDIR));
    }
    char tried[MAX_CAND * (CAND_MAX + 8)];
    list_tried(&c, tried, sizeof tried);
    return gb_error_set(GB_ENOINPUT, "cannot find the gearbench data folder (tried %s); "
                                     "set GEARBENCH_DATA_DIR", tried);
}

int gb_data_path(const char *name, char *buf, size_t n)
{
    if (name == NULL || name[0] == '\0' || name[0] == '/')
        return gb_error_set(GB_EINVAL, "gb_data_path: '%s' is not a path relative to the "
                                       "data folder", name != NULL ? name : "(null)");
    if (buf == NULL || n == 0)
        return gb_error_set(GB_EINVAL, "gb_data_path: no buffer");
    cand_list c;
    candidates(&c);
    char real[PATH_MAX];
    char path[PATH_MAX + CAND_MAX];
    for (size_t i = 0; i < c.n; i++) {
        if (realpath(c.dir[i], real) == NULL)
            continue;
        int len = snprintf(path, sizeof path, "%s/%s", real, name);
        if (len < 0 || (size_t)len >= sizeof path)
            continue;
        if (access(path, R_OK) == 0)
            return copy_out(path, buf, n);
    }
    if (c.from_env) {
        snprintf(path, sizeof path, "%s/%s", c.dir[0], name);
        return gb_error_set(GB_ENOINPUT, "cannot open '%s' (GEARBENCH_DATA_DIR): %s", path,
                            access(path, R_OK) != 0 ? strerror(errno) : "cannot resolve it");
    }
    char tried[MAX_CAND * (CAND_MAX + 8)];
    list_tried(&c, tried, sizeof tried);
    return gb_error_set(GB_ENOINPUT, "cannot find '%s' in the gearbench data folders (tried %s); "
                                     "set GEARBENCH_DATA_DIR", name, tried);
}
