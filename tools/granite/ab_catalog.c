/* granite ab: the observables by name. What a scene offers follows from what it has: walls
 * give their stresses, the ratios of opposite side walls and the floor's share of the
 * weight; a 2D scene's velocity field the vortex (the belt study's circulation and flow
 * core); any scene the heap's angle of repose and settle time. The default set is chosen by
 * the scene: a heap (at most one wall) or a walled box. */
#include "ab.h"

#include <stdio.h>
#include <string.h>

typedef struct obs_kind {
    const char *name, *unit, *label, *doc;
    int needs;   /* 0 any scene, 1 walls, 2 a 2D scene */
} obs_kind;

/* the observables one name gives; "sigma_n" without a wall stands for every wall */
static const obs_kind kinds[] = {
    {"particles", "1", "particles", "the particles at the end", 0},
    {"repose", "deg", "angle of repose", "the heap's free-surface slope at the end (the top "
     "grain per radial bin, fitted from 20 to 80 % of the height; --up names the vertical)", 0},
    {"settle", "s", "settle time", "from the last stage's start to when the translational "
     "kinetic energy per particle stays below the threshold (--settle-ke); '-' if never", 0},
    {"sigma_n", "N/m", "sigma_n", "a wall's normal stress, window mean (sigma_n:W; alone: "
     "every wall)", 1},
    {"tau", "N/m", "tau", "a wall's shear stress, window mean (tau:W; alone: every wall)", 1},
    {"fn", "N", "normal force", "a wall's normal force sum, window mean (fn:W; alone: every "
     "wall)", 1},
    {"ratio", "1", "sigma_n ratio", "sigma_n of wall A over wall B per batch (ratio:A/B)", 1},
    {"ratios", "1", "", "ratio:A/B for every pair of side walls pushed from opposite sides "
     "(the later over the earlier; side: the mean force on it is more across than along "
     "gravity)", 1},
    {"floor_share", "1", "floor share of the weight", "the normal force on the floors (walls "
     "the mean force pushes along gravity) over the weight, per batch", 1},
    {"circulation", "m^2/s", "circulation", "of the window's mean velocity field, per batch",
     2},
    {"core_ratio", "1", "core strain rate / outside", "the mean strain rate inside the "
     "closed streamline at 60 % of the stream-function extremum over that outside the "
     "shear layers (the 2 cells along the sides and floor), per batch", 2},
    {"centre_x", "m", "vortex centre x", "the stream-function extremum's position", 2},
    {"centre_y", "m", "vortex centre y", "the stream-function extremum's height", 2},
    {"flow", "", "", "circulation and core_ratio", 2},
};
#define NKINDS (sizeof kinds / sizeof kinds[0])

static const obs_kind *find_kind(const char *name, size_t len)
{
    for (size_t k = 0; k < NKINDS; k++)
        if (strlen(kinds[k].name) == len && !strncmp(kinds[k].name, name, len))
            return &kinds[k];
    return NULL;
}

static int has_wall(const ab_config *c, const char *name, size_t len)
{
    for (int w = 0; w < c->nwalls; w++)
        if (strlen(c->wall[w]) == len && !strncmp(c->wall[w], name, len))
            return 1;
    return 0;
}

static void wall_list(const ab_config *c, char *buf, size_t n)
{
    buf[0] = 0;
    for (int w = 0; w < c->nwalls; w++)
        snprintf(buf + strlen(buf), n - strlen(buf), "%s%s", w ? ", " : "", c->wall[w]);
    if (!c->nwalls)
        snprintf(buf, n, "none");
}

/* the wall part of "kind:W" or "ratio:A/B"; 0 when it names walls the scene has */
static int check_walls(const ab_config *c, const obs_kind *k, const char *arg)
{
    char walls[1200];
    wall_list(c, walls, sizeof walls);
    const char *slash = strchr(arg, '/');
    int ratio = !strcmp(k->name, "ratio");
    int ok = ratio ? slash && has_wall(c, arg, (size_t)(slash - arg)) &&
                         has_wall(c, slash + 1, strlen(slash + 1))
                   : !strcmp(k->name, "sigma_n") || !strcmp(k->name, "tau") ||
                         !strcmp(k->name, "fn") ? has_wall(c, arg, strlen(arg)) : 0;
    if (ok)
        return EXIT_OK;
    fprintf(stderr, "granite ab: --observe: '%s:%s' %s (walls: %s)\n", k->name, arg,
            ratio ? "needs ratio:A/B of two walls of the scene" :
            strchr("sf", k->name[0]) || !strcmp(k->name, "tau") ? "names no wall of the scene"
                                                               : "takes no argument",
            walls);
    return EXIT_USAGE;
}

static int check_one(const ab_config *c, const char *spec)
{
    const char *colon = strchr(spec, ':');
    size_t len = colon ? (size_t)(colon - spec) : strlen(spec);
    const obs_kind *k = find_kind(spec, len);
    if (!k) {
        fprintf(stderr, "granite ab: --observe: unknown observable '%s' (granite ab SCENARIO "
                "a b --observe list shows those of the scene)\n", spec);
        return EXIT_USAGE;
    }
    if ((k->needs == 1 && !c->nwalls) || (k->needs == 2 && c->dim != 2)) {
        fprintf(stderr, "granite ab: --observe: '%s' needs %s\n", spec,
                k->needs == 1 ? "a scene with walls" : "a 2D scene (its velocity field)");
        return EXIT_USAGE;
    }
    if (colon || !strcmp(k->name, "ratio"))
        return colon ? check_walls(c, k, colon + 1) : check_walls(c, k, "");
    return EXIT_OK;
}

static int add_spec(ab_config *c, const char *s, size_t len)
{
    if (c->nspecs == AB_MAX_SPECS || len >= AB_OBS_NAME) {
        fprintf(stderr, "granite ab: --observe: at most %d names of at most %d characters\n",
                AB_MAX_SPECS, AB_OBS_NAME - 1);
        return EXIT_USAGE;
    }
    snprintf(c->specs[c->nspecs], AB_OBS_NAME, "%.*s", (int)len, s);
    return check_one(c, c->specs[c->nspecs++]);
}

int ab_check_specs(ab_config *c)
{
    c->nspecs = 0;
    const char *list = c->observe;
    if (!list)   /* by scene: a heap, or a walled box (2D: its flow too) */
        list = c->nwalls <= 1 ? "particles,repose,settle"
               : c->dim == 2 ? "particles,sigma_n,ratios,floor_share,flow"
                             : "particles,sigma_n,ratios,floor_share";
    for (const char *p = list; *p;) {
        size_t len = strcspn(p, ",");
        int rc = len ? add_spec(c, p, len) : EXIT_OK;
        if (rc)
            return rc;
        p += len + (p[len] == ',');
    }
    if (!c->nspecs) {
        fprintf(stderr, "granite ab: --observe: no observable named\n");
        return EXIT_USAGE;
    }
    return EXIT_OK;
}

void ab_list_observables(const ab_config *c, FILE *f)
{
    char walls[1200];
    wall_list(c, walls, sizeof walls);
    fprintf(f, "observables of %s (%dD, walls: %s; W: a wall's name):\n", c->scenario, c->dim,
            walls);
    for (size_t k = 0; k < NKINDS; k++) {
        const obs_kind *o = &kinds[k];
        if ((o->needs == 1 && !c->nwalls) || (o->needs == 2 && c->dim != 2))
            continue;
        fprintf(f, "  %-12s %s%s%s%s\n", o->name, o->doc, o->unit[0] ? " [" : "", o->unit,
                o->unit[0] ? "]" : "");
    }
    fprintf(f, "default here:");
    for (int k = 0; k < c->nspecs; k++)
        fprintf(f, "%s%s", k ? "," : " ", c->specs[k]);
    fprintf(f, "\n");
}

void ab_obs_label(const ab_config *c, const char *name, char *label, size_t n,
                  const char **unit)
{
    const char *colon = strchr(name, ':');
    const obs_kind *k = find_kind(name, colon ? (size_t)(colon - name) : strlen(name));
    *unit = k ? k->unit : "";
    if (k && c->dim == 3 && !strcmp(k->unit, "N/m"))
        *unit = "Pa";   /* per metre of depth in 2D, per square metre in 3D */
    if (k && !strcmp(k->name, "ratio") && colon) {
        const char *slash = strchr(colon, '/');
        snprintf(label, n, "sigma_n %.*s / %s", slash ? (int)(slash - colon - 1) : 0,
                 colon + 1, slash ? slash + 1 : "");
    } else if (k && colon) {
        snprintf(label, n, "%s %s", k->label, colon + 1);
    } else {
        snprintf(label, n, "%s", k ? k->label : name);
    }
}
