/* A clearing task's memory (ctl.h): the names it acts on, and what it does
 * after each pick. */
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

int ctl_same_place(const double a[2], const double b[2])
{
    return hypot(a[0] - b[0], a[1] - b[1]) < CTL_TASK_SAME_PLACE_M;
}

static int near_any(const double (*at)[2], int n, const double xy[2])
{
    for (int i = 0; i < n; i++)
        if (ctl_same_place(at[i], xy))
            return 1;
    return 0;
}

static void remember(double (*at)[2], int *n, const double xy[2])
{
    if (*n >= CTL_TASK_MAX_PLACES)
        return;
    at[*n][0] = xy[0];
    at[*n][1] = xy[1];
    (*n)++;
}

void ctl_task_tries_init(ctl_task_tries *t)
{
    *t = (ctl_task_tries){0};
    t->other_grasp_at[0] = t->other_grasp_at[1] = 1e3;
}

int ctl_task_skipped(const ctl_task_tries *t, const double xy[2])
{
    return near_any(t->skip, t->nskip, xy);
}

int ctl_task_first_grasp(ctl_task_tries *t, const double xy[2])
{
    t->other_grasp = ctl_same_place(t->other_grasp_at, xy);
    t->other_grasp_at[0] = t->other_grasp_at[1] = 1e3;
    return t->other_grasp;
}

ctl_task_next ctl_task_after(ctl_task_tries *t, const double xy[2], ctl_pick_outcome r)
{
    switch (r) {
    case CTL_PICK_MOVED:
        return CTL_NEXT_CHECK_SCENE;
    case CTL_PICK_FAULT:
        return ++t->faults > CTL_TASK_MAX_FAULTS ? CTL_NEXT_FAIL : CTL_NEXT_RECOVER;
    case CTL_PICK_NOT_ONLY_TARGET:
        if (t->other_grasp)
            break;
        t->replans++;
        t->other_grasp_at[0] = xy[0];
        t->other_grasp_at[1] = xy[1];
        return CTL_NEXT_OTHER_GRASP;
    case CTL_PICK_SLIPPED:
        if (t->slips >= CTL_TASK_MAX_SLIPS)
            break;
        t->slips++;
        return CTL_NEXT_PICK_AGAIN;
    case CTL_PICK_REFUSED:
        if (near_any(t->refused, t->nrefused, xy))
            break;
        t->refusals++;
        remember(t->refused, &t->nrefused, xy);
        return CTL_NEXT_LOOK_AGAIN;
    case CTL_PICK_MISSED:
        break;
    }
    remember(t->skip, &t->nskip, xy);
    return CTL_NEXT_SKIP;
}
