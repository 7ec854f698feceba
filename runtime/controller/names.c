/* The names a task acts on (ctl.h). */
#include "ctl.h"

#include <math.h>

const char *ctl_task_label(const ctl_seen *start, int n, const ctl_seen *s, double radius_m)
{
    const ctl_seen *best = NULL;
    double bd = radius_m;
    for (int i = 0; i < n; i++) {
        double d = hypot(start[i].o.center[0] - s->o.center[0], start[i].o.center[1] - s->o.center[1]);
        if (d < bd && start[i].label[0]) {
            best = &start[i];
            bd = d;
        }
    }
    return best ? best->label : s->label;
}
