/* A resolved contact chain: the plugins of the four slots, their instances and where each
 * keeps its history. The host (src/host/chain.c) builds one from a scenario's contact group;
 * the engine runs it once per batch (src/engine/chain.c). This is the contract between the
 * two layers: plain data, no libconfig, no files. */
#ifndef GR_ENGINE_CHAIN_H
#define GR_ENGINE_CHAIN_H

#include <granite/plugin.h>
#include <stdbool.h>
#include <stddef.h>

#define GR_SLOTS 4            /* normal, damping, tangential, rolling */
#define GR_MAX_STATE 512      /* bytes of history per contact, all slots together */

/* one plugin instance with its parsed parameter values */
typedef struct gr_slot {
    const gr_plugin *desc;     /* NULL: the slot is empty */
    const char *file;          /* the shared object it came from, for messages */
    void *self;
    gr_value *values;          /* owned, one per spec entry */
    int nvalues;
    size_t state_offset;       /* offset of this slot's state inside a contact's history */
} gr_slot;

typedef struct gr_chain {
    gr_slot slot[GR_SLOTS];
    size_t state_size;         /* sum of the slots' state sizes, each 8-byte aligned */
    uint32_t needs;            /* union of the slots' needs */
    uint32_t provides;
} gr_chain;

/* "normal", "damping", "tangential", "rolling" */
const char *gr_slot_name(int slot);

/* Releases the instances of ch. A wall's chain may share slots with the scene's (inherit):
 * those stay for the scene's own release. */
void gr_slot_release(gr_slot *slot);
void gr_chain_release(gr_chain *ch, const gr_chain *inherit);

#endif
