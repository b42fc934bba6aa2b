/* The scenario's text before and after libconfig reads it. libconfig 1.5 has three habits a
 * user should never meet: it reads an integer beyond 32 bits as its low 32 bits (count =
 * 4294967297 gives 1), it exits the process from its scanner when an @include names a
 * folder, and its syntax errors name only the line ("syntax error"). So the text is read
 * here, its @include files are checked, its wide integers are marked 64-bit (the L suffix
 * libconfig knows) so that every range check sees the true value, and a syntax error is
 * located again here, by the same grammar, to name its column and token. */
#include "scene/scene.h"

#include <ctype.h>
#include <errno.h>
#include <limits.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>

#define MAX_SCENARIO_BYTES (64u << 20)

int gr_sc_text_read(const char *path, char **text, gr_diag *d)
{
    struct stat st;
    *text = NULL;
    if (stat(path, &st))
        return gr_diag_set(d, GR_ERR_IO, "%s: cannot read scenario: %s", path, strerror(errno));
    if (S_ISDIR(st.st_mode))
        return gr_diag_set(d, GR_ERR_IO, "%s: cannot read scenario: it is a folder, not a "
                           "scenario file", path);
    if (!S_ISREG(st.st_mode) || (uintmax_t)st.st_size > MAX_SCENARIO_BYTES)
        return gr_diag_set(d, GR_ERR_IO, "%s: cannot read scenario: not a regular file of at "
                           "most %u MiB", path, MAX_SCENARIO_BYTES >> 20);
    FILE *f = fopen(path, "rb");
    if (!f)
        return gr_diag_set(d, GR_ERR_IO, "%s: cannot read scenario: %s", path, strerror(errno));
    char *s = malloc((size_t)st.st_size + 1);
    size_t n = s ? fread(s, 1, (size_t)st.st_size, f) : 0;
    int err = ferror(f);
    fclose(f);
    if (!s)
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory reading %s", path);
    if (err) {
        free(s);
        return gr_diag_set(d, GR_ERR_IO, "%s: cannot read scenario: read error", path);
    }
    s[n] = 0;
    if (strlen(s) != n) {   /* libconfig would stop at the NUL and parse half a file */
        free(s);
        return gr_diag_set(d, GR_ERR_INVALID, "%s: not a scenario file: it holds a NUL byte "
                           "(binary data?)", path);
    }
    *text = s;
    return GR_OK;
}

/* ---- a lexer of libconfig's syntax (comments, strings, numbers, names, punctuation) ---- */

typedef enum { T_END, T_NAME, T_BOOL, T_INT, T_FLOAT, T_STRING, T_PUNCT, T_BAD } tok_kind;

typedef struct lex {
    const char *s;
    size_t at;
    int line;
    size_t line_start;
    tok_kind kind;             /* the current token */
    size_t start, len;
    int tline, tcol;
} lex;

static void advance(lex *lx)
{
    if (lx->s[lx->at] == '\n') {
        lx->line++;
        lx->line_start = lx->at + 1;
    }
    lx->at++;
}

static void skip_to_eol(lex *lx)
{
    while (lx->s[lx->at] && lx->s[lx->at] != '\n')
        advance(lx);
}

static void skip_blank(lex *lx)
{
    for (;;) {
        const char *p = lx->s + lx->at;
        if (*p && isspace((unsigned char)*p)) {
            advance(lx);
        } else if (*p == '#' || (p[0] == '/' && p[1] == '/') || !strncmp(p, "@include", 8)) {
            skip_to_eol(lx);
        } else if (p[0] == '/' && p[1] == '*') {
            advance(lx);
            advance(lx);
            while (lx->s[lx->at] && strncmp(lx->s + lx->at, "*/", 2))
                advance(lx);
            if (lx->s[lx->at]) {
                advance(lx);
                advance(lx);
            }
        } else {
            return;
        }
    }
}

static bool name_char(char c)
{
    return isalnum((unsigned char)c) || c == '_' || c == '*' || c == '-';
}

static void lex_number(lex *lx)
{
    const char *s = lx->s;
    bool flt = false;
    if (s[lx->at] == '-' || s[lx->at] == '+')
        advance(lx);
    if (s[lx->at] == '0' && (s[lx->at + 1] == 'x' || s[lx->at + 1] == 'X')) {
        advance(lx);
        advance(lx);
        while (isxdigit((unsigned char)s[lx->at]))
            advance(lx);
    } else {
        while (isdigit((unsigned char)s[lx->at]) || s[lx->at] == '.') {
            flt |= s[lx->at] == '.';
            advance(lx);
        }
        if (s[lx->at] == 'e' || s[lx->at] == 'E') {
            flt = true;
            advance(lx);
            if (s[lx->at] == '-' || s[lx->at] == '+')
                advance(lx);
            while (isdigit((unsigned char)s[lx->at]))
                advance(lx);
        }
    }
    if (!flt && s[lx->at] == 'L')
        advance(lx);
    lx->kind = flt ? T_FLOAT : T_INT;
    if (name_char(s[lx->at]) || s[lx->at] == '.') {   /* 12abc, 1.5L: no number of libconfig's */
        while (name_char(s[lx->at]) || s[lx->at] == '.')
            advance(lx);
        lx->kind = T_BAD;
    }
}

static void next(lex *lx)
{
    skip_blank(lx);
    const char *p = lx->s + lx->at;
    lx->start = lx->at;
    lx->tline = lx->line;
    lx->tcol = (int)(lx->at - lx->line_start) + 1;
    if (!*p) {
        lx->kind = T_END;
    } else if (*p == '"') {
        advance(lx);
        while (lx->s[lx->at] && lx->s[lx->at] != '"') {
            if (lx->s[lx->at] == '\\' && lx->s[lx->at + 1])
                advance(lx);
            advance(lx);
        }
        lx->kind = lx->s[lx->at] ? T_STRING : T_BAD;
        if (lx->s[lx->at])
            advance(lx);
    } else if (isdigit((unsigned char)*p) || ((*p == '-' || *p == '+' || *p == '.') &&
               (isdigit((unsigned char)p[1]) || (p[1] == '.' && isdigit((unsigned char)p[2]))))) {
        lex_number(lx);
    } else if (isalpha((unsigned char)*p) || *p == '*') {
        while (name_char(lx->s[lx->at]))
            advance(lx);
        size_t n = lx->at - lx->start;
        lx->kind = (n == 4 && !strncasecmp(p, "true", 4)) ||
                   (n == 5 && !strncasecmp(p, "false", 5)) ? T_BOOL : T_NAME;
    } else if (strchr("=:;,[](){}", *p)) {
        advance(lx);
        lx->kind = T_PUNCT;
    } else {
        advance(lx);
        lx->kind = T_BAD;
    }
    lx->len = lx->at - lx->start;
}

/* ---- 64-bit integers ---------------------------------------------------------------- */

/* an integer literal without L that does not fit libconfig's int: 1 (needs L), 0 (fits),
 * -1 (beyond 64 bits as well) */
static int too_wide(const char *s, size_t n)
{
    char buf[80];
    if (n >= sizeof buf || s[n - 1] == 'L')
        return n >= sizeof buf ? -1 : 0;
    memcpy(buf, s, n);
    buf[n] = 0;
    errno = 0;
    char *end;
    bool hex = strpbrk(buf, "xX") != NULL;
    long long v = hex ? (long long)strtoull(buf, &end, 16) : strtoll(buf, &end, 10);
    if (hex && buf[0] == '-')
        return 0;   /* not libconfig's syntax: its own error says so */
    if (errno == ERANGE)
        return -1;
    return hex ? (unsigned long long)v > 0x7fffffffull : v < INT_MIN || v > INT_MAX;
}

int gr_sc_text_widen(const char *path, const char *text, char **out, gr_diag *d)
{
    size_t n = strlen(text), cap = n + 64, len = 0, from = 0;
    char *o = malloc(cap);
    if (!o)
        return gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
    lex lx = {.s = text, .line = 1};
    for (next(&lx); lx.kind != T_END; next(&lx)) {
        int w = lx.kind == T_INT ? too_wide(text + lx.start, lx.len) : 0;
        if (w < 0) {
            free(o);
            return gr_diag_set(d, GR_ERR_INVALID, "%s:%d:%d: integer %.*s is beyond the 64-bit "
                               "range", path, lx.tline, lx.tcol, (int)(lx.len < 40 ? lx.len : 40),
                               text + lx.start);
        }
        if (!w)
            continue;
        size_t end = lx.start + lx.len;
        if (len + (end - from) + 2 + (n - end) >= cap) {
            char *q = realloc(o, cap = 2 * cap + (end - from) + 2);
            if (!q) {
                free(o);
                return gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
            }
            o = q;
        }
        memcpy(o + len, text + from, end - from);
        len += end - from;
        o[len++] = 'L';
        from = end;
    }
    if (len + (n - from) + 1 > cap) {
        char *q = realloc(o, len + (n - from) + 1);
        if (!q) {
            free(o);
            return gr_diag_set(d, GR_ERR_NOMEM, "out of memory");
        }
        o = q;
    }
    memcpy(o + len, text + from, n - from + 1);
    *out = o;
    return GR_OK;
}

/* ---- @include: only regular files reach libconfig (a folder makes it exit) ------------ */

int gr_sc_text_includes(const char *path, const char *text, gr_diag *d)
{
    int line = 1;
    for (const char *p = text; *p; line++) {
        const char *eol = strchr(p, '\n'), *q = p + strspn(p, " \t");
        size_t n = eol ? (size_t)(eol - p) : strlen(p);
        if (!strncmp(q, "@include", 8)) {
            const char *a = strchr(q, '"'), *b = a ? strchr(a + 1, '"') : NULL;
            char inc[4096];
            struct stat st;
            if (!a || !b || b > p + n || (size_t)(b - a) >= sizeof inc)
                return gr_diag_set(d, GR_ERR_INVALID, "%s:%d: @include needs a quoted file "
                                   "name", path, line);
            snprintf(inc, sizeof inc, "%.*s", (int)(b - a - 1), a + 1);
            const char *why = stat(inc, &st) ? strerror(errno) : S_ISDIR(st.st_mode)
                              ? "it is a folder" : !S_ISREG(st.st_mode) ? "not a regular file"
                              : NULL;
            if (why)
                return gr_diag_set(d, GR_ERR_INVALID, "%s:%d: @include \"%s\": %s", path, line,
                                   inc, why);
        }
        p += n + (eol != NULL);
    }
    return GR_OK;
}

/* ---- where a syntax error is: the grammar again, stopping at the first token that does
 * not fit it --------------------------------------------------------------------------- */

typedef struct parse {
    lex lx;
    bool failed;
    bool open_string;          /* a string never closed: libconfig names a later line */
    int line, col;
    char tok[40];
    const char *expected;
} parse;

static void fail(parse *ps, const char *expected)
{
    if (ps->failed)
        return;
    lex *lx = &ps->lx;
    ps->failed = true;
    ps->open_string = lx->kind == T_BAD && lx->s[lx->start] == '"';
    ps->line = lx->tline;
    ps->col = lx->tcol;
    ps->expected = expected;
    if (lx->kind == T_END)
        snprintf(ps->tok, sizeof ps->tok, "the end of the file");
    else {   /* the token up to its line's end (an open string runs on), 30 bytes at most */
        size_t n = strcspn(lx->s + lx->start, "\n");
        n = n < lx->len ? n : lx->len;
        snprintf(ps->tok, sizeof ps->tok, "'%.*s'", (int)(n < 30 ? n : 30), lx->s + lx->start);
    }
}

static bool is(const parse *ps, char c)
{
    return ps->lx.kind == T_PUNCT && ps->lx.s[ps->lx.start] == c;
}

static bool scalar(parse *ps)
{
    tok_kind k = ps->lx.kind;
    if (k != T_BOOL && k != T_INT && k != T_FLOAT && k != T_STRING)
        return false;
    next(&ps->lx);
    while (k == T_STRING && ps->lx.kind == T_STRING)   /* adjacent strings are joined */
        next(&ps->lx);
    return true;
}

static void settings(parse *ps, char close);

static void value(parse *ps)
{
    if (ps->failed || scalar(ps))
        return;
    if (is(ps, '[') || is(ps, '(')) {
        char close = is(ps, '[') ? ']' : ')';
        next(&ps->lx);
        if (is(ps, close)) {
            next(&ps->lx);
            return;
        }
        for (;;) {   /* an element after every comma: libconfig takes no trailing comma */
            if (close == ']' && !scalar(ps))
                return fail(ps, "a number, string or boolean in an array");
            if (close == ')')
                value(ps);
            if (ps->failed)
                return;
            bool comma = is(ps, ','), end = is(ps, close);
            if (!comma && !end)
                return fail(ps, close == ']' ? "',' or ']'" : "',' or ')'");
            next(&ps->lx);
            if (end)
                return;
        }
    }
    if (is(ps, '{')) {
        next(&ps->lx);
        settings(ps, '}');
        if (!ps->failed)
            next(&ps->lx);
        return;
    }
    fail(ps, ps->lx.kind == T_BAD && ps->lx.s[ps->lx.start] == '"' ? "a closing '\"'"
                                                                     : "a value");
}

static void settings(parse *ps, char close)
{
    while (!ps->failed && !(close ? is(ps, close) : ps->lx.kind == T_END)) {
        if (ps->lx.kind != T_NAME)
            return fail(ps, close ? "a setting name or '}'" : "a setting name");
        next(&ps->lx);
        if (!is(ps, '=') && !is(ps, ':'))
            return fail(ps, "'=' or ':' after the setting name");
        next(&ps->lx);
        value(ps);
        if (!ps->failed && (is(ps, ';') || is(ps, ',')))
            next(&ps->lx);
        if (close && ps->lx.kind == T_END)
            return fail(ps, "'}'");
    }
}

bool gr_sc_syntax_where(const char *text, int line, char *buf, size_t n)
{
    parse ps = {.lx = {.s = text, .line = 1}};
    next(&ps.lx);
    settings(&ps, 0);
    if (!ps.failed || (ps.line != line && !(ps.open_string && ps.line < line)))
        return false;   /* not where libconfig stopped: say only what libconfig said */
    snprintf(buf, n, "%d:%d: syntax error at %s (expected %s)", ps.line, ps.col, ps.tok,
             ps.expected);
    return true;
}
