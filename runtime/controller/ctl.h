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

/* Joint state as the drives report it, published by the loop with a sequence
 * lock (odd while being written). */
typedef struct ctl_state {
    atomic_uint seq;
    double q[HDP_UR5E_DOF];   /* radians */
    double qd[HDP_UR5E_DOF];  /* rad/s */
    double width;             /* gripper opening, metres */
    uint8_t status[HDP_CAN_NODES];
    int valid;                /* a state frame of every node has arrived */
} ctl_state;

typedef struct ctl_loop {
    hdp_can_bus *bus;
    hdp_can_rx rx;
    ctl_state state;
    uint8_t seen[HDP_CAN_NODES];
    /* motion: the planner fills traj[1 - active] and then sets pending */
    hdp_traj traj[2];
    atomic_int pending;       /* 0, or 1 + index of a trajectory to start */
    atomic_int busy;          /* 1 while a trajectory runs */
    atomic_int aborted;       /* set when a drive fault stopped a trajectory */
    atomic_long width_um;     /* gripper target, micrometres */
    int active;
    double traj_t;            /* seconds into the running trajectory */
    int64_t last_ns;          /* time of the previous cycle */
    int holding_init;         /* q_cmd holds the measured position */
    double q_cmd[HDP_UR5E_DOF], qd_cmd[HDP_UR5E_DOF];
    uint8_t seq_cmd[HDP_CAN_NODES], seq_sync;
    int64_t last_heartbeat_ns;
    /* statistics */
    uint64_t cycles, missed, frames_sent, frames_received;
    atomic_uint_fast64_t faults_seen; /* also read by the task executor, while the loop runs */
    uint32_t jitter_hist[CTL_JITTER_BINS];
} ctl_loop;

void ctl_loop_init(ctl_loop *l, hdp_can_bus *bus, double width_m);
/* One cycle at time now_ns: CAN in, trajectory, CAN out. No heap, no blocking. */
void ctl_loop_cycle(ctl_loop *l, int64_t now_ns);
/* Records the lateness of a cycle's wake-up (ns after its due time). */
void ctl_loop_record_lateness(ctl_loop *l, int64_t late_ns);
/* The p-quantile (0..1) of the lateness histogram, microseconds. */
double ctl_loop_jitter_us(const ctl_loop *l, double p);
/* A consistent copy of the measured state. */
void ctl_loop_read_state(ctl_loop *l, ctl_state *out);

/* Planner side: start trajectory t (copied) and wait for it to finish.
 * Returns 0 when done, -1 when a drive fault aborted it. */
int ctl_loop_run_traj(ctl_loop *l, const hdp_traj *t);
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
    hdp_traj traj;      /* a joint motion */
} ctl_step;

typedef struct ctl_plan {
    ctl_step step[CTL_PLAN_MAX_STEPS];
    int n;
    int rejected;       /* candidate motions refused by the collision check */
} ctl_plan;

/* The work cell (table, bin) and the objects (other than the target) into w. */
hdp_rb_status ctl_world_build(hdp_cl_world *w, const ctl_object *objs, int n);
/* Plans home -> grasp target -> into the bin (slot k) -> home, every motion
 * within the arm's limits and collision-checked. */
hdp_rb_status ctl_plan_pick_place(hdp_cl_world *w, const double q_now[HDP_UR5E_DOF],
                                  const ctl_object *target, int slot, double speed, ctl_plan *plan);
/* The place of bin slot k: x, y, and the height the object's bottom is let go at. */
void ctl_bin_slot(int slot, double to[3]);
/* The same to the place to (x, y, bottom height; the bin's or a spot on the
 * table), trying the grasp directions from the first-th on (a re-plan after a
 * grasp that pinched another object); HDP_RB_ERR_RANGE when none is left. */
hdp_rb_status ctl_plan_pick_place_from(hdp_cl_world *w, const double q_now[HDP_UR5E_DOF], const ctl_object *target,
                                       const double to[3], double speed, int first, ctl_plan *plan);
/* After a fault while holding target: straight up, over the bin (slot k),
 * open, home. */
hdp_rb_status ctl_plan_drop(hdp_cl_world *w, const double q_now[HDP_UR5E_DOF], const ctl_object *target, int slot,
                            double speed, ctl_plan *plan);
/* After a grasp let go: straight up with the fingers open at width (the
 * obstacle ignore, the object they were around, not checked), then home. */
hdp_rb_status ctl_plan_retreat(hdp_cl_world *w, const double q_now[HDP_UR5E_DOF], int ignore, double width,
                               double speed, ctl_plan *plan);
/* A collision-checked motion from q_now to the home pose. */
hdp_rb_status ctl_plan_home(hdp_cl_world *w, const double q_now[HDP_UR5E_DOF], double speed,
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
