/* The tools' output paths (--out, --json, --work), made or refused before any
 * work is done, so a long run never ends in "cannot write". */
#ifndef EV_OUTPATHS_H
#define EV_OUTPATHS_H

#include <stddef.h>

/* Makes the folder dir and its parents unless they exist, then checks that
 * files can be made in it: 0, or -1 with err filled (the path and why). */
int ev_out_dir(const char *dir, char *err, size_t err_bytes);
/* The same for the folder of the file path, and path itself writable when
 * it exists (it is not created or changed). */
int ev_out_file(const char *path, char *err, size_t err_bytes);

#endif
