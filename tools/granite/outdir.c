/* Output folders: a new run never mixes with an earlier one. A folder holding files a run
 * writes (the library's, a study's) is "used"; granite run refuses it unless told
 * --overwrite, and then removes exactly those files, after the new run's scenario has
 * passed its checks, so a refused scenario leaves the earlier run as it was. Files that no
 * run writes are left alone. */
#include "cli.h"

#include "belt_vortex.h"

#include <dirent.h>
#include <errno.h>
#include <fnmatch.h>
#include <stdbool.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* what granite run writes into DIR itself; the library's files are gr_run_output_files() */
static const char *const cli_files[] = {"run.args", "run.args.tmp", NULL};

/* the studies' files, each list NULL-terminated */
static const char *const *const study_files[] = {gr_belt_vortex_files};

static bool matches(const char *const *patterns, const char *name)
{
    for (int k = 0; patterns[k]; k++)
        if (!fnmatch(patterns[k], name, 0))
            return true;
    return false;
}

static bool known(const char *name)
{
    if (matches(cli_files, name) || matches(gr_run_output_files(), name))
        return true;
    for (size_t s = 0; s < sizeof study_files / sizeof *study_files; s++)
        if (matches(study_files[s], name))
            return true;
    return false;
}

/* calls fn on every run file of dir; the count of them, or -1 when dir cannot be read
 * (a folder that does not exist holds none) */
static int each_run_file(const char *dir, int (*fn)(const char *dir, const char *name))
{
    DIR *d = opendir(dir);
    if (!d)
        return errno == ENOENT ? 0 : -1;
    int n = 0;
    for (struct dirent *e; (e = readdir(d));)
        if (known(e->d_name)) {
            if (fn && fn(dir, e->d_name)) {
                n = -1;
                break;
            }
            n++;
        }
    closedir(d);
    return n;
}

static char first_found[256];

static int note_first(const char *dir, const char *name)
{
    (void)dir;
    if (!first_found[0] || strcmp(name, first_found) < 0)   /* readdir's order is arbitrary */
        snprintf(first_found, sizeof first_found, "%s", name);
    return 0;
}

static int remove_one(const char *dir, const char *name)
{
    char path[4400];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    if (unlink(path) == 0 || errno == ENOENT)
        return 0;
    fprintf(stderr, "granite: error: --overwrite: cannot remove %s: %s\n", path, strerror(errno));
    return -1;
}

int cli_outdir_check(const char *cmd, const char *dir, int overwrite)
{
    first_found[0] = 0;
    int n = each_run_file(dir, note_first);
    if (n < 0) {
        fprintf(stderr, "granite %s: error: cannot read the output folder %s: %s\n", cmd, dir,
                strerror(errno));
        return EXIT_IO;
    }
    if (n == 0 || overwrite)
        return EXIT_OK;
    fprintf(stderr, "granite %s: error: the output folder %s already holds a run (%s%s): a new "
            "run would mix with it; nothing was written. Give --overwrite to replace that run "
            "(its %d file%s are removed first), or another folder with -o\n", cmd, dir,
            first_found, n > 1 ? " and more" : "", n, n > 1 ? "s" : "");
    return EXIT_USAGE;
}

int cli_outdir_clear(const char *dir)
{
    return each_run_file(dir, remove_one) < 0 ? EXIT_IO : EXIT_OK;
}

int cli_mkdir_p(const char *dir)
{
    char buf[4096];
    snprintf(buf, sizeof buf, "%s", dir);
    for (char *p = buf + 1; *p; p++)
        if (*p == '/') {
            *p = 0;
            mkdir(buf, 0777);
            *p = '/';
        }
    return mkdir(buf, 0777) == 0 || errno == EEXIST ? 0 : -1;
}
