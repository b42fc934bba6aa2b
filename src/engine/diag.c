/* Diagnostics helpers shared by the core. */
#include "internal.h"

#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

int gr_diag_prefix(gr_diag *d, const char *fmt, ...)
{
    if (!d)
        return GR_ERR_INVALID;
    char head[512], rest[GR_DIAG_MSG];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(head, sizeof head, fmt, ap);
    va_end(ap);
    memcpy(rest, d->msg, sizeof rest);
    size_t hl = strlen(head);
    if (hl + 2 >= sizeof d->msg)
        hl = sizeof d->msg - 3;
    memcpy(d->msg, head, hl);
    memcpy(d->msg + hl, ": ", 2);
    size_t room = sizeof d->msg - hl - 3;
    size_t rl = strnlen(rest, room);
    memcpy(d->msg + hl + 2, rest, rl);
    d->msg[hl + 2 + rl] = 0;
    return d->status;
}

void *gr_xcalloc(size_t n, size_t size)
{
    if (n == 0 || size == 0)
        return calloc(1, 1);
    return calloc(n, size);
}
