/* The controller: the 500 Hz CAN master loop and the pick-and-place planner.
 * Internal to runtime/controller. */
#ifndef HDP_CONTROLLER_CTL_H
#define HDP_CONTROLLER_CTL_H

#include <stdatomic.h>
#include <stdint.h>

#include "robot/can.h"
#include "robot/collision.h"
#include "robot/ur5e.h"

#define CTL_PERIOD_NS 2000000LL          /* 500 Hz */
#define CTL_JITTER_BINS 20000            /* 1 us bins: lateness histogram up to 20 ms */
#define CTL_STEAL_CPUS 64                /* CPUs whose steal time is followed */
#define CTL_STEAL_SNAPS 6                /* steal readings kept, the newest last */

/* Why missed cycles were late (ctl_loop_record_wake, ctl_loop_record_steal).
 * A miss is the guest scheduler's when the thread's run delay grew by at
 * least half its lateness since the previous wake; else the host's when the
 * steal of a CPU the loop woke on (at the previous or this wake) advanced
 * between a reading a steal tick before the previous wake and the first
 * reading a tick after the miss (steal is seen in whole USER_HZ ticks); else
 * the loop's own. A miss that adds at most a period to the lateness carried
 * over from the previous wake (the wakes catching up after a stall) has the
 * cause of the miss before it, and the run delay is weighed against the
 * lateness a miss adds. Misses of a burst share one pending window. Without
 * a source, a miss is counted as the loop's own. */
typedef struct ctl_steal_snap {
    int64_t t_ns;                        /* CLOCK_MONOTONIC of the reading */
    int n;                               /* CPUs in steal_ns */
    int64_t steal_ns[CTL_STEAL_CPUS];    /* steal so far, ns; -1 unknown */
} ctl_steal_snap;

typedef enum ctl_miss_cause {
    CTL_MISS_NONE,                       /* no miss judged yet */
    CTL_MISS_GUEST,
    CTL_MISS_PENDING,                    /* waiting for a steal reading: the host's or own */
    CTL_MISS_OWN
} ctl_miss_cause;

typedef struct ctl_offcpu_track {
    int64_t tick_ns;                     /* the steal's resolution; 0: no steal source */
    int64_t prev_late_ns;                /* lateness of the previous wake */
    ctl_miss_cause prev_cause;           /* of the latest miss */
    int64_t prev_run_delay_ns;           /* at the previous wake; -1 unknown */
    int prev_cpu;                        /* CPU of the previous wake; -1 unknown */
    ctl_steal_snap snap[CTL_STEAL_SNAPS];
    int nsnap;
    uint64_t pending;                    /* misses waiting for a steal reading */
    uint64_t pending_cpus;               /* bit k: CPU k (CPUs >= 64 are not followed) */
    int64_t pending_until_ns;            /* resolved by the first reading at or after this */
    ctl_steal_snap pending_base;         /* the reading the window starts from */
    uint64_t missed_guest, missed_host, missed_own;
} ctl_offcpu_track;

/* Joint state as the drives report it, published by the loop with a sequence
 * lock (odd while being written). */
typedef struct ctl_state {
    atomic_uint seq;
    double q[ROBOT_UR5E_DOF];   /* radians */
    double qd[ROBOT_UR5E_DOF];  /* rad/s */
    double width;             /* gripper opening, metres */
    uint8_t status[ROBOT_CAN_NODES];
    int valid;                /* a state frame of every node has arrived */
} ctl_state;

typedef struct ctl_loop {
    robot_can_bus *bus;
    robot_can_rx rx;          /* STATE frames verified with the drives' key, counted by refusal reason */
    robot_can_key key;        /* the controller's CAN key: SYNC, COMMAND and its heartbeat are sealed with it */
    robot_can_fv fv;          /* the FV of the frames it seals: the realtime clock, rising */
    uint64_t now_us;          /* the realtime clock at this cycle, microseconds */
    ctl_state state;
    uint8_t seen[ROBOT_CAN_NODES];
    /* motion: the planner fills traj[1 - active] and then sets pending */
    robot_traj traj[2];
    atomic_int pending;       /* 0, or 1 + index of a trajectory to start */
    atomic_int busy;          /* 1 while a trajectory runs */
    atomic_int aborted;       /* set when a drive fault stopped a trajectory */
    atomic_int stopped;       /* set when the loop's thread has ended: nothing will run a trajectory */
    atomic_long width_um;     /* gripper target, micrometres */
    int active;
    double traj_t;            /* seconds into the running trajectory */
    int64_t last_ns;          /* time of the previous cycle */
    int holding_init;         /* q_cmd holds the measured position */
    double q_cmd[ROBOT_UR5E_DOF], qd_cmd[ROBOT_UR5E_DOF];
    int64_t last_heartbeat_ns;
    /* statistics */
    uint64_t cycles, missed, frames_sent, frames_received;
    atomic_uint_fast64_t faults_seen; /* also read by the task executor, while the loop runs */
    uint32_t jitter_hist[CTL_JITTER_BINS];
    ctl_offcpu_track off;
} ctl_loop;

/* keys: the bus's (robot_can_keys_load); NULL for a loop that sends
 * nothing (the statistics' tests). Frames sealed before its start minus
 * ROBOT_CAN_FV_SKEW_US are never accepted. */
void ctl_loop_init(ctl_loop *l, robot_can_bus *bus, const robot_can_keys *keys, double width_m);
/* One cycle at time now_ns: CAN in, trajectory, CAN out. No heap, no blocking. */
void ctl_loop_cycle(ctl_loop *l, int64_t now_ns);
/* Records the lateness of a cycle's wake-up (ns after its due time) with
 * no off-CPU source: a miss counts as the loop's own. */
void ctl_loop_record_lateness(ctl_loop *l, int64_t late_ns);
/* The same for a wake at now_ns (CLOCK_MONOTONIC) with the thread's run
 * delay so far (ns, -1 unknown) and the CPU it woke on (-1 unknown). */
void ctl_loop_record_wake(ctl_loop *l, int64_t now_ns, int64_t late_ns, int64_t run_delay_ns, int cpu);
/* Steal time is read in ticks of tick_ns (0: not readable): call before the
 * first wake. */
void ctl_loop_set_steal_tick(ctl_loop *l, int64_t tick_ns);
/* A reading at t_ns of each CPU's steal so far (n CPUs, ns, -1 unknown):
 * settles the pending misses whose window it closes. */
void ctl_loop_record_steal(ctl_loop *l, int64_t t_ns, const int64_t *steal_ns, int n);
/* Misses still pending (no reading after them yet) count as the loop's own. */
void ctl_loop_offcpu_flush(ctl_loop *l);
/* The p-quantile (0..1) of the lateness histogram, microseconds. */
double ctl_loop_jitter_us(const ctl_loop *l, double p);
/* A consistent copy of the measured state. */
void ctl_loop_read_state(ctl_loop *l, ctl_state *out);

/* Planner side: start trajectory t (copied) and wait for it to finish.
 * Returns 0 when done, -1 when a drive fault aborted it or the loop's thread
 * has ended (stopped: nothing would ever finish it). */
int ctl_loop_run_traj(ctl_loop *l, const robot_traj *t);
void ctl_loop_set_gripper(ctl_loop *l, double width_m);

/* ---- pick and place ---- */
typedef struct ctl_object {
    int id;
    double center[3];   /* box centre, metres (z: half height above the table) */
    double half[3];     /* major, minor horizontal half sizes, half height */
    double yaw;         /* major axis direction */
} ctl_object;

#define CTL_PLAN_MAX_STEPS 12

typedef struct ctl_step {
    double width;       /* gripper opening set before the motion, metres */
    robot_traj traj;      /* a joint motion */
} ctl_step;

typedef struct ctl_plan {
    ctl_step step[CTL_PLAN_MAX_STEPS];
    int n;
    int rejected;       /* candidate motions refused by the collision check */
    int blocked_by;     /* the last refused motion's obstacle: an object id, or CTL_OBSTACLE_* */
    int blocked_step;   /* and the step it was for */
} ctl_plan;

/* An object of the scene's list, as the controller keeps it. */
#define CTL_LABEL_MAX 32
typedef struct ctl_seen {
    ctl_object o;
    char label[CTL_LABEL_MAX];
    int source;            /* robot_object_t.SOURCE_* */
} ctl_seen;

/* The name a task acts on for s: the name of the object seen within radius_m
 * of it when the task began (start, n), else s's own. The arm hides and
 * touches objects as it works; a track the scene process makes anew from such
 * a partial view is named anew, and once named a cup "cube" mid-task, which the
 * task then cleared (bench-control scene 11, 2026-12-18). */
const char *ctl_task_label(const ctl_seen *start, int n, const ctl_seen *s, double radius_m);

/* Whether table positions a and b (x, y metres) are within CTL_TASK_SAME_PLACE_M. */
int ctl_same_place(const double a[2], const double b[2]);

/* How one pick and place ended. */
typedef enum ctl_pick_outcome {
    CTL_PICK_FAULT = -1,      /* a drive fault stopped the motion */
    CTL_PICK_MISSED,          /* the fingers closed on nothing */
    CTL_PICK_MOVED,           /* held through the plan and let go at the place */
    CTL_PICK_NOT_ONLY_TARGET, /* the pinch held another object too: opened before any lift */
    CTL_PICK_SLIPPED,         /* the object left the fingers on the way */
    CTL_PICK_REFUSED          /* no plan: out of reach, too wide, or a collision on every grasp */
} ctl_pick_outcome;

/* What the task does next about that object. */
typedef enum ctl_task_next {
    CTL_NEXT_CHECK_SCENE, /* it was placed: look whether anything else moved */
    CTL_NEXT_RECOVER,     /* home after the fault, look again */
    CTL_NEXT_OTHER_GRASP, /* look again, then the other grasp direction at that place */
    CTL_NEXT_PICK_AGAIN,  /* look again and pick it again */
    CTL_NEXT_LOOK_AGAIN,  /* a plan refused: once per place, planned again from a fresh look */
    CTL_NEXT_SKIP,        /* left for the rest of the task */
    CTL_NEXT_FAIL         /* too many faults: the task fails */
} ctl_task_next;

/* A task's tries, by place on the table. A refused plan is planned once more
 * from a fresh look before its object is skipped: the object list is of one
 * frame, and a one-frame sliver of a track beside the target refused the
 * grasp of a cup that was then left behind (bench-control scene 14, bc16,
 * 2026-12-18). */
#define CTL_TASK_MAX_PLACES 32
#define CTL_TASK_SAME_PLACE_M 0.03 /* a place this near one remembered is that one; an object seen
                                      farther from where it stood has moved */
#define CTL_TASK_MAX_SLIPS 4       /* picks started again after a slip, per task */
#define CTL_TASK_MAX_FAULTS 3      /* faults recovered from, per task */
typedef struct ctl_task_tries {
    double skip[CTL_TASK_MAX_PLACES][2];    /* places left alone, x y metres */
    double refused[CTL_TASK_MAX_PLACES][2]; /* places whose plan was refused once */
    int nskip, nrefused;
    double other_grasp_at[2]; /* the place the next pick starts at the other grasp, else far away */
    int other_grasp;          /* the pick under way is that one */
    int faults, slips, replans, refusals;
} ctl_task_tries;
void ctl_task_tries_init(ctl_task_tries *t);
/* Whether the object at xy (metres) is left alone. */
int ctl_task_skipped(const ctl_task_tries *t, const double xy[2]);
/* The grasp direction a pick at xy starts from: 1 (the other) right after a
 * pinch there held another object, else 0. Call once per pick, before it. */
int ctl_task_first_grasp(ctl_task_tries *t, const double xy[2]);
/* What to do after the pick at xy ended in r; counts the tries. */
ctl_task_next ctl_task_after(ctl_task_tries *t, const double xy[2], ctl_pick_outcome r);

#define CTL_OBSTACLE_TABLE 1000
#define CTL_OBSTACLE_BIN 1001
/* What the last refused motion of a pick and place was, and what was in its
 * way (objs: the objects of the world, by id), e.g. "lift: against the object
 * at 0.55 -0.12", into buf. */
void ctl_plan_blocked_str(const ctl_plan *plan, const ctl_object *objs, int n, char *buf, size_t len);

/* The work cell (table, bin) and the objects (other than the target) into w. */
robot_status ctl_world_build(hdp_cl_world *w, const ctl_object *objs, int n);
/* Plans home -> grasp target -> into the bin (slot k) -> home, every motion
 * within the arm's limits and collision-checked. */
robot_status ctl_plan_pick_place(hdp_cl_world *w, const double q_now[ROBOT_UR5E_DOF],
                                  const ctl_object *target, int slot, double speed, ctl_plan *plan);
/* The place of bin slot k: x, y, and the height the object's bottom is let go
 * at from above the walls (what a fault's drop uses). */
void ctl_bin_slot(int slot, double to[3]);

/* What the robot put in the bin, as piles per slot: the object is lowered into
 * the bin to just above its slot's pile and let go there, not dropped from
 * above the walls (a drop from there tipped a 7 cm toy off a cube and over
 * the wall: bench-control scene 4). The robot cannot see into the bin, so the
 * piles are what it put there since the person last said the bin was empty. */
#define CTL_BIN_SLOTS 9
#define CTL_BIN_RELEASE_GAP_M 0.02 /* the object's bottom above its slot's pile when let go */
typedef struct ctl_bin {
    double pile_m[CTL_BIN_SLOTS]; /* height of what was put in each slot, metres above the bin floor */
} ctl_bin;
void ctl_bin_empty(ctl_bin *b);
/* The slot with the lowest pile, and its place: x, y, and the bottom height to let go
 * at (the pile plus the gap, at most the drop from above the walls). */
int ctl_bin_choose(const ctl_bin *b, double to[3]);
/* An object of that height (metres) let go into the slot. */
void ctl_bin_put(ctl_bin *b, int slot, double height_m);
/* The same to the place to (x, y, bottom height; the bin's or a spot on the
 * table), trying the grasp directions from the first-th on (a re-plan after a
 * grasp that pinched another object); ROBOT_ERR_RANGE when none is left. */
robot_status ctl_plan_pick_place_from(hdp_cl_world *w, const double q_now[ROBOT_UR5E_DOF], const ctl_object *target,
                                       const double to[3], double speed, int first, ctl_plan *plan);
/* After a fault while holding target: straight up, over the bin (slot k),
 * open, home. */
robot_status ctl_plan_drop(hdp_cl_world *w, const double q_now[ROBOT_UR5E_DOF], const ctl_object *target, int slot,
                            double speed, ctl_plan *plan);
/* After a grasp let go: straight up with the fingers open at width (the
 * obstacle ignore, the object they were around, not checked), then home. */
robot_status ctl_plan_retreat(hdp_cl_world *w, const double q_now[ROBOT_UR5E_DOF], int ignore, double width,
                               double speed, ctl_plan *plan);
/* A collision-checked motion from q_now to the home pose. */
robot_status ctl_plan_home(hdp_cl_world *w, const double q_now[ROBOT_UR5E_DOF], double speed,
                            ctl_plan *plan);

/* ---- the gripper's report after closing, and while carrying ---- */
#define CTL_GRASP_STALL_M 0.003 /* fingers stopped this much wider than commanded: something is between them */

typedef enum ctl_grasp_outcome {
    CTL_GRASP_HELD,            /* the gripper holds the target (and only it) */
    CTL_GRASP_MISSED,          /* the fingers closed on nothing */
    CTL_GRASP_NOT_ONLY_TARGET, /* stopped by something, but not the target alone: another object in the pinch */
    CTL_GRASP_SLIPPED          /* held, then the object left the fingers */
} ctl_grasp_outcome;

/* The outcome of a closed gripper from its commanded and measured openings
 * (metres) and its "target held" report. */
ctl_grasp_outcome ctl_grasp_judge(double width_cmd_m, double width_m, int target_held);
const char *ctl_grasp_outcome_str(ctl_grasp_outcome g);

#endif
