/* Work-precision diagrams with PLplot: log-log panels, one curve per knob, PNG. */
#ifndef GR_BENCH_WPLOT_H
#define GR_BENCH_WPLOT_H

#define WP_MAX_POINTS 16
#define WP_MAX_SERIES 8
#define WP_MAX_PANELS 4

typedef struct wp_series {
    char name[64];
    int n;
    double x[WP_MAX_POINTS], y[WP_MAX_POINTS];
    char label[WP_MAX_POINTS][24];   /* written beside each marker ("" for none) */
    int lines;                       /* join the points (a swept number), else markers only */
} wp_series;

typedef struct wp_panel {
    char title[96], xlabel[96], ylabel[96];
    int nseries;
    wp_series s[WP_MAX_SERIES];
    double floor;                    /* a dashed horizontal line (noise floor); <= 0: none */
    char floor_label[96];
    double hx, hy;                   /* a ring around this point (the default preset); 0: none */
} wp_panel;

/* panels side by side in one PNG of w x h pixels; returns 0, or -1 with a message on stderr */
int wp_draw(const wp_panel *panels, int np, const char *caption, const char *path, int w,
            int h);

#endif
