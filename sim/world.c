/* The MuJoCo world: loading, joint drives, grasping, placing objects. */
#include "sim.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "robot/workcell.h"

/* PD drive gains per joint: N m/rad and N m s/rad. */
static const double kp[ROBOT_UR5E_DOF] = {3000, 3000, 2000, 500, 500, 300};
static const double kd[ROBOT_UR5E_DOF] = {150, 150, 100, 20, 20, 10};
#define OBJECT_MASS_KG 0.15
/* The velocity loop's set-point limit, a fraction of the rated speed: the
 * joints overshoot it under the other joints' reaction torques (test_sim
 * an_over_fast_command_is_held_to_the_rated_speed: 1.08 of the rating on
 * joint 4 with the limit at the rating, 1.004 on joint 3 at 0.9, 0.96 at 0.85). */
#define DRIVE_V_REF_MAX 0.85

int sim_read_inventory(const char *path, sim_object *obj, int cap, int *n, char *err, size_t errlen)
{
    FILE *f = fopen(path, "r");
    if (!f) {
        snprintf(err, errlen, "cannot read inventory %s", path);
        return -1;
    }
    char line[1024];
    *n = 0;
    while (fgets(line, sizeof line, f)) {
        if (line[0] == '#' || line[0] == '\n')
            continue;
        if (*n >= cap) {
            snprintf(err, errlen, "%s: more than %d objects", path, cap);
            fclose(f);
            return -1;
        }
        sim_object *o = &obj[*n];
        memset(o, 0, sizeof *o);
        if (sscanf(line, "%31s %31s %255s %lf %lf %lf", o->name, o->label, o->stl, &o->size[0],
                   &o->size[1], &o->size[2]) != 6) {
            snprintf(err, errlen, "%s: bad line: %.60s", path, line);
            fclose(f);
            return -1;
        }
        o->mass = OBJECT_MASS_KG;
        (*n)++;
    }
    fclose(f);
    return 0;
}

static int id_of(const mjModel *m, int type, const char *name)
{
    return mj_name2id(m, type, name);
}

static int bind_ids(sim_world *w)
{
    const mjModel *m = w->m;
    char name[48];
    for (int j = 0; j < ROBOT_UR5E_DOF; j++) {
        snprintf(name, sizeof name, "j%d", j + 1);
        int jid = id_of(m, mjOBJ_JOINT, name);
        snprintf(name, sizeof name, "m%d", j + 1);
        w->act[j] = id_of(m, mjOBJ_ACTUATOR, name);
        if (jid < 0 || w->act[j] < 0)
            return -1;
        w->qadr[j] = m->jnt_qposadr[jid];
        w->dofadr[j] = m->jnt_dofadr[jid];
    }
    for (int s = 0; s < 2; s++) {
        snprintf(name, sizeof name, "finger%d", s);
        int jid = id_of(m, mjOBJ_JOINT, name);
        w->finger_geom[s] = id_of(m, mjOBJ_GEOM, name);
        snprintf(name, sizeof name, "f%d", s);
        w->finger_act[s] = id_of(m, mjOBJ_ACTUATOR, name);
        if (jid < 0 || w->finger_act[s] < 0 || w->finger_geom[s] < 0)
            return -1;
        w->finger_qadr[s] = m->jnt_qposadr[jid];
    }
    w->gripper_body = id_of(m, mjOBJ_BODY, "gripper");
    for (int i = 0; i < w->nobj; i++) {
        sim_object *o = &w->obj[i];
        snprintf(name, sizeof name, "obj_%s", o->name);
        o->body = id_of(m, mjOBJ_BODY, name);
        o->geom = id_of(m, mjOBJ_GEOM, name);
        int jid = id_of(m, mjOBJ_JOINT, name);
        if (o->body < 0 || o->geom < 0 || jid < 0)
            return -1;
        o->qadr = m->jnt_qposadr[jid];
        o->dofadr = m->jnt_dofadr[jid];
    }
    return w->gripper_body < 0 ? -1 : 0;
}

static int keep_alloc(sim_world *w)
{
    w->good_qpos = malloc(sizeof(mjtNum) * (size_t)w->m->nq);
    w->good_qvel = malloc(sizeof(mjtNum) * (size_t)w->m->nv);
    return w->good_qpos && w->good_qvel ? 0 : -1;
}

static void keep_state(sim_world *w)
{
    memcpy(w->good_qpos, w->d->qpos, sizeof(mjtNum) * (size_t)w->m->nq);
    memcpy(w->good_qvel, w->d->qvel, sizeof(mjtNum) * (size_t)w->m->nv);
    w->good_time = w->d->time;
}

int sim_world_load(sim_world *w, const sim_object *obj, int n, const double q0[ROBOT_UR5E_DOF],
                   char *err, size_t errlen)
{
    memset(w, 0, sizeof *w);
    w->grasped = -1;
    w->target = -1;
    w->bad_object = -1;
    if (n > SIM_MAX_OBJECTS) {
        snprintf(err, errlen, "too many objects");
        return -1;
    }
    memcpy(w->obj, obj, (size_t)n * sizeof *obj);
    w->nobj = n;
    size_t cap = 1 << 20;
    char *xml = malloc(cap);
    mjVFS *vfs = malloc(sizeof *vfs);
    if (!xml || !vfs) {
        free(xml);
        free(vfs);
        snprintf(err, errlen, "out of memory");
        return -1;
    }
    size_t len = sim_mjcf(obj, n, xml, cap);
    mj_defaultVFS(vfs);
    int rc = -1;
    if (len && mj_makeEmptyFileVFS(vfs, "workcell.xml", (int)len) == 0) {
        memcpy(vfs->filedata[mj_findFileVFS(vfs, "workcell.xml")], xml, len);
        w->m = mj_loadXML("workcell.xml", vfs, err, (int)errlen);
    }
    mj_deleteVFS(vfs);
    free(vfs);
    free(xml);
    if (w->m && (w->d = mj_makeData(w->m)) && bind_ids(w) == 0 && keep_alloc(w) == 0) {
        for (int j = 0; j < ROBOT_UR5E_DOF; j++)
            w->d->qpos[w->qadr[j]] = w->servo_q[j] = q0[j];
        for (int i = 0; i < n; i++)
            sim_world_park(w, i);
        mj_forward(w->m, w->d);
        w->finger_sp = sim_world_gripper_width(w);
        keep_state(w);
        rc = 0;
    } else if (w->m) {
        snprintf(err, errlen, "model lacks an expected joint, actuator or body");
    }
    return rc;
}

void sim_world_free(sim_world *w)
{
    free(w->good_qpos);
    free(w->good_qvel);
    w->good_qpos = w->good_qvel = NULL;
    if (w->d)
        mj_deleteData(w->d);
    if (w->m)
        mj_deleteModel(w->m);
    w->d = NULL;
    w->m = NULL;
}

void sim_world_joints(const sim_world *w, double q[ROBOT_UR5E_DOF], double qd[ROBOT_UR5E_DOF])
{
    for (int j = 0; j < ROBOT_UR5E_DOF; j++) {
        q[j] = w->d->qpos[w->qadr[j]];
        qd[j] = w->d->qvel[w->dofadr[j]];
    }
}

double sim_world_gripper_width(const sim_world *w)
{
    return w->d->qpos[w->finger_qadr[0]] + w->d->qpos[w->finger_qadr[1]];
}

int sim_world_find(const sim_world *w, const char *name)
{
    for (int i = 0; i < w->nobj; i++)
        if (strcmp(w->obj[i].name, name) == 0)
            return i;
    return -1;
}

static void set_free_pose(sim_world *w, int i, const double pos[3], const double quat[4])
{
    mjtNum *q = w->d->qpos + w->obj[i].qadr;
    for (int k = 0; k < 3; k++)
        q[k] = pos[k];
    for (int k = 0; k < 4; k++)
        q[3 + k] = quat[k];
    for (int k = 0; k < 6; k++)
        w->d->qvel[w->obj[i].dofadr + k] = 0;
}

void sim_world_place(sim_world *w, int i, double x, double y, double yaw)
{
    double pos[3] = {x, y, 0.002}, quat[4] = {cos(yaw / 2), 0, 0, sin(yaw / 2)};
    set_free_pose(w, i, pos, quat);
    mj_forward(w->m, w->d);
    keep_state(w);
}

void sim_world_park(sim_world *w, int i)
{
    double pos[3] = {3.0 + 0.3 * i, 3.0, -0.745}, quat[4] = {1, 0, 0, 0};
    set_free_pose(w, i, pos, quat);
    keep_state(w);
}

int sim_world_object_at(const sim_world *w, double x, double y)
{
    int best = -1;
    double bd = 0.05;
    for (int i = 0; i < w->nobj; i++) {
        const mjtNum *p = w->d->xpos + 3 * w->obj[i].body;
        double d = hypot(p[0] - x, p[1] - y);
        if (d < bd) {
            bd = d;
            best = i;
        }
    }
    return best;
}

int sim_world_target_at(const sim_world *w, const char *label, double x, double y)
{
    int best = -1;
    double bd = SIM_TARGET_LABEL_M;
    for (int i = 0; label[0] && i < w->nobj; i++) {
        const mjtNum *p = w->d->xpos + 3 * w->obj[i].body;
        double d = hypot(p[0] - x, p[1] - y);
        if (d < bd && strcmp(w->obj[i].label, label) == 0) {
            bd = d;
            best = i;
        }
    }
    return best >= 0 ? best : sim_world_object_at(w, x, y);
}

void sim_world_set_target(sim_world *w, int i)
{
    w->target = i;
}

double sim_world_torque(const sim_world *w, int j)
{
    return w->d->ctrl[w->act[j]];
}

/* The objects touching each finger, as bit masks over the object indices. */
static void finger_touches(const sim_world *w, unsigned touch[2])
{
    const mjData *d = w->d;
    touch[0] = touch[1] = 0;
    for (int c = 0; c < d->ncon; c++) {
        int a = d->contact[c].geom1, b = d->contact[c].geom2;
        for (int s = 0; s < 2; s++) {
            int other = a == w->finger_geom[s] ? b : b == w->finger_geom[s] ? a : -1;
            for (int i = 0; other >= 0 && i < w->nobj; i++)
                if (w->obj[i].geom == other)
                    touch[s] |= 1u << i;
        }
    }
}

/* The gripper's report: the fingers stopped wider than commanded, both on the
 * target and on nothing else. Without a declared target, on one object. The
 * object is held by the fingers' friction only. */
static void grasp_update(sim_world *w, double width_cmd)
{
    unsigned t[2];
    finger_touches(w, t);
    w->finger_touch = t[0] | t[1];
    int stalled = sim_world_gripper_width(w) > width_cmd + SIM_GRIP_STALL_M;
    unsigned want = w->target >= 0 ? 1u << w->target : t[0] & t[1];
    int one = want && !(want & (want - 1));
    w->grasped = -1;
    if (stalled && one && t[0] == want && t[1] == want)
        for (int i = 0; i < w->nobj; i++)
            if (want == 1u << i)
                w->grasped = i;
}

/* The object owning qpos address a (qpos 1) or DOF a (qpos 0), -1 for an arm or finger joint. */
static int object_of(const sim_world *w, int a, int qpos)
{
    for (int i = 0; i < w->nobj; i++) {
        int first = qpos ? w->obj[i].qadr : w->obj[i].dofadr;
        if (a >= first && a < first + (qpos ? 7 : 6))
            return i;
    }
    return -1;
}

/* MuJoCo reset the world after a bad step: put back the last kept state. */
static void undo_reset(sim_world *w, int bad_object)
{
    mjData *d = w->d;
    memcpy(d->qpos, w->good_qpos, sizeof(mjtNum) * (size_t)w->m->nq);
    memcpy(d->qvel, w->good_qvel, sizeof(mjtNum) * (size_t)w->m->nv);
    memset(d->qacc_warmstart, 0, sizeof(mjtNum) * (size_t)w->m->nv);
    d->time = w->good_time;
    w->bad_object = bad_object;
    for (int i = 0; i < w->nobj; i++)
        memset(d->qvel + w->obj[i].dofadr, 0, 6 * sizeof(mjtNum));
    w->bad_streak++;
    if (w->bad_object >= 0) /* out of the contact that blew up */
        d->qpos[w->obj[w->bad_object].qadr + 2] += 0.005 * w->bad_streak;
    w->recoveries++;
    mj_forward(w->m, d);
}

/* A drive: position loop into a velocity loop whose set-point never exceeds
 * the joint's rated speed (a cascaded servo drive), gravity compensated. The
 * position set-point itself moves at most at the rated speed. */
static double drive_torque(sim_world *w, int j, double q_cmd, double qd_cmd)
{
    const mjData *d = w->d;
    double vmax = robot_ur5e_v_max[j], step = vmax * SIM_TIMESTEP_S;
    double dq = fmax(-step, fmin(step, q_cmd - w->servo_q[j]));
    int limited = fabs(q_cmd - w->servo_q[j]) > step;
    w->servo_q[j] += dq;
    double v_ff = limited ? dq / SIM_TIMESTEP_S : fmax(-vmax, fmin(vmax, qd_cmd));
    double v_ref = v_ff + kp[j] / kd[j] * (w->servo_q[j] - d->qpos[w->qadr[j]]);
    v_ref = fmax(-DRIVE_V_REF_MAX * vmax, fmin(DRIVE_V_REF_MAX * vmax, v_ref));
    double tau = kd[j] * (v_ref - d->qvel[w->dofadr[j]]) + d->qfrc_bias[w->dofadr[j]];
    return fmax(-robot_ur5e_torque_max[j], fmin(robot_ur5e_torque_max[j], tau));
}

void sim_world_step(sim_world *w, const double q[ROBOT_UR5E_DOF], const double qd[ROBOT_UR5E_DOF],
                    double width_m)
{
    mjData *d = w->d;
    for (int j = 0; j < ROBOT_UR5E_DOF; j++)
        d->ctrl[w->act[j]] = drive_torque(w, j, q[j], qd[j]);
    /* the fingers' set-point moves at the gripper's closing speed: fingers driven at the
     * servo's full force hit an object at metres per second and fling it away */
    double want = fmax(0.0, fmin(HDP_GRIPPER_OPEN_MAX, width_m)), step = 2 * SIM_FINGER_SPEED_M_S * SIM_TIMESTEP_S;
    w->finger_sp += fmax(-step, fmin(step, want - w->finger_sp));
    for (int s = 0; s < 2; s++)
        d->ctrl[w->finger_act[s]] = w->finger_sp / 2;
    static const int bad[] = {mjWARN_BADQPOS, mjWARN_BADQVEL, mjWARN_BADQACC};
    for (int k = 0; k < 3; k++)
        d->warning[bad[k]].number = 0; /* a reset clears them, then counts its own */
    mj_step(w->m, d);
    int object = -1, reset = 0;
    for (int k = 0; k < 3; k++)
        if (d->warning[bad[k]].number) {
            object = object_of(w, d->warning[bad[k]].lastinfo, bad[k] == mjWARN_BADQPOS);
            reset = 1;
        }
    if (reset)
        undo_reset(w, object);
    else {
        w->bad_streak = 0;
        keep_state(w);
    }
    grasp_update(w, width_m);
}
