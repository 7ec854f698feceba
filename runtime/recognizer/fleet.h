/* The recognizer in a fleet (issue 31, docs/fleet.md): transport-free, like
 * server.h. A recognizer whose configuration names a fleet ([fleet] name)
 *   - stamps each change it makes with its label's next version (a Lamport
 *     clock per label: one above the highest it has taken) and its own
 *     principal id, and marks the label to share;
 *   - takes a label's state from another recognizer only when its
 *     (version, origin) is above the one it holds: a tombstone forgets, a
 *     category replaces what it holds of that label when it last came from
 *     elsewhere, and is merged (hdp_category_import) when this robot made
 *     the label's last version itself; a merge that added views is a change
 *     of its own, shared in turn;
 *   - journals every one of those like a teach (journal.h, store.h).
 * A person's forget, undo and rename (hdpmsg_fleet_request_t) are changes of
 * this kind; a list answers what the robot knows. */
#ifndef REC_FLEET_H
#define REC_FLEET_H

#include "hdpmsg_fleet_category_t.h"
#include "hdpmsg_fleet_list_t.h"
#include "server.h"

/* Sets up the fleet's state before the model directory is restored (called
 * by rec_server_open when cfg->fleet_name is set). */
rec_status rec_fleet_open(rec_server *s, rec_why *why);
void rec_fleet_close(rec_server *s);

/* Who this recognizer is in the fleet: its principal id (the versions it
 * makes) and its name (the core's origin for what it is taught). */
void rec_fleet_set_self(rec_server *s, uint32_t principal, const char *name);

/* Before a teach or correct is applied: its version, origin and clock. */
void rec_fleet_stamp(rec_server *s, rec_change *c);
/* After a change was applied and journaled: its label(s) to share. */
void rec_fleet_changed(rec_server *s, const rec_change *c);

/* One hdpmsg_fleet_request_t from HDP_FLEET_REQUEST. Forget, undo and rename
 * fill *out (return 0); a list fills *list (return 1, its entries point into
 * the server); -1 when the message is not a request (nobody to answer). */
int rec_fleet_handle_request(rec_server *s, const void *data, size_t bytes, const rec_sender *from,
                             int64_t recv_ns, hdpmsg_result_t *out, hdpmsg_fleet_list_t *list);

/* One hdpmsg_fleet_category_t from HDP_FLEET, already verified as sent by
 * a principal with the share right (sender); 1 when it changed the model,
 * 0 when it was stale or our own, -1 when refused (counted, logged). */
int rec_fleet_take(rec_server *s, const void *data, size_t bytes, uint32_t sender);

/* The next label to share into *out (its blob points into the server, valid
 * until the next call); 0, or -1 when none is left. all: also every label
 * whose last version this robot made (a sync: each label is sent again by its
 * maker, not by every robot that holds it; a bridge sends the other sites'). */
int rec_fleet_next(rec_server *s, hdpmsg_fleet_category_t *out, int all);

#endif
