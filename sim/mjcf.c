/* The MJCF of the work cell, written from the UR5e's public parameters
 * (runtime/include/robot/ur5e.h) and the work-cell layout (runtime/include/robot/workcell.h). */
#include "sim.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>

#include "robot/workcell.h"

typedef struct out {
    char *buf;
    size_t cap, len;
    int overflow;
} out;

static void put(out *o, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(o->buf + o->len, o->len < o->cap ? o->cap - o->len : 0, fmt, ap);
    va_end(ap);
    if (n < 0 || o->len + (size_t)n >= o->cap)
        o->overflow = 1;
    else
        o->len += (size_t)n;
}

static const double armature[ROBOT_UR5E_DOF] = {0.3, 0.3, 0.2, 0.05, 0.05, 0.05}; /* kg m^2, reflected rotor */

/* Link i: a capsule from its body origin (DH frame i-1 after the joint) to
 * (a_i, 0, d_i), with the link's mass spread along it as a rod. */
static void link_geom(out *o, int i)
{
    double a = robot_ur5e_a[i], d = robot_ur5e_d[i], r = robot_ur5e_link_radius[i], mass = robot_ur5e_mass[i];
    double len = fabs(a) + fabs(d);
    double perp = mass * len * len / 12 + mass * r * r / 4, axial = mass * r * r / 2;
    int along_x = fabs(a) > fabs(d);
    put(o, "<inertial pos=\"%.4f 0 %.4f\" mass=\"%.3f\" diaginertia=\"%.6f %.6f %.6f\"/>\n",
        a / 2, d / 2, mass, along_x ? axial : perp, perp, along_x ? perp : axial);
    put(o, "<geom name=\"link%d\" class=\"arm\" type=\"capsule\" fromto=\"0 0 0 %.4f 0 %.4f\" size=\"%.3f\"/>\n",
        i + 1, a, d, r);
}

static void gripper(out *o)
{
    put(o, "<body name=\"gripper\" pos=\"0 0 %.4f\">\n", robot_ur5e_d[5]);
    put(o, "<inertial pos=\"0 0 0.04\" mass=\"0.9\" diaginertia=\"0.002 0.002 0.001\"/>\n");
    put(o, "<geom name=\"palm\" class=\"arm\" type=\"box\" pos=\"0 0 %.4f\" size=\"%.4f %.4f %.4f\"/>\n",
        HDP_GRIPPER_PALM_HZ, HDP_GRIPPER_PALM_HX, HDP_GRIPPER_PALM_HY, HDP_GRIPPER_PALM_HZ);
    put(o, "<site name=\"tcp\" pos=\"0 0 %.4f\" size=\"0.005\"/>\n", HDP_GRIPPER_TCP_Z);
    for (int s = 0; s < 2; s++) {
        double sign = s ? -1.0 : 1.0;
        put(o, "<body name=\"finger%d\" pos=\"0 0 %.4f\">\n", s, 2 * HDP_GRIPPER_PALM_HZ + HDP_GRIPPER_FINGER_HZ);
        put(o, "<inertial pos=\"0 0 0\" mass=\"0.05\" diaginertia=\"2e-5 2e-5 1e-5\"/>\n");
        put(o, "<joint name=\"finger%d\" type=\"slide\" axis=\"%g 0 0\" limited=\"true\" range=\"0 %.4f\" "
               "damping=\"5\" armature=\"0.01\"/>\n", s, sign, HDP_GRIPPER_OPEN_MAX / 2);
        put(o, "<geom name=\"finger%d\" class=\"arm\" type=\"box\" pos=\"%.4f 0 0\" size=\"%.4f %.4f %.4f\" "
               "condim=\"4\" friction=\"1.5 0.02 0.001\"/>\n", s, sign * HDP_GRIPPER_FINGER_HX,
            HDP_GRIPPER_FINGER_HX, HDP_GRIPPER_FINGER_HY, HDP_GRIPPER_FINGER_HZ);
        put(o, "</body>\n");
    }
    put(o, "</body>\n");
}

static void arm(out *o)
{
    for (int i = 0; i < ROBOT_UR5E_DOF; i++) {
        double pa = i ? robot_ur5e_a[i - 1] : 0, pd = i ? robot_ur5e_d[i - 1] : 0;
        double al = i ? robot_ur5e_alpha[i - 1] : 0;
        put(o, "<body name=\"link%d\" pos=\"%.4f 0 %.4f\" quat=\"%.9f %.9f 0 0\">\n", i + 1, pa, pd,
            cos(al / 2), sin(al / 2));
        put(o, "<joint name=\"j%d\" type=\"hinge\" axis=\"0 0 1\" limited=\"true\" range=\"%.6f %.6f\" "
               "armature=\"%g\" damping=\"1\" ref=\"0\"/>\n", i + 1, -robot_ur5e_q_max[i],
            robot_ur5e_q_max[i], armature[i]);
        link_geom(o, i);
    }
    gripper(o);
    for (int i = 0; i < ROBOT_UR5E_DOF; i++)
        put(o, "</body>\n");
}

static void bin(out *o)
{
    double h = ROBOT_WC_BIN_HEIGHT / 2, wl = ROBOT_WC_BIN_WALL / 2, in = ROBOT_WC_BIN_HALF;
    double cx = ROBOT_WC_BIN_CX, cy = ROBOT_WC_BIN_CY, off = in + wl;
    put(o, "<geom name=\"bin_floor\" class=\"static\" type=\"box\" pos=\"%.4f %.4f %.4f\" size=\"%.4f %.4f %.4f\" rgba=\".2 .3 .6 1\"/>\n",
        cx, cy, wl, in + 2 * wl, in + 2 * wl, wl);
    put(o, "<geom name=\"bin_wall0\" class=\"static\" type=\"box\" pos=\"%.4f %.4f %.4f\" size=\"%.4f %.4f %.4f\" rgba=\".2 .3 .6 1\"/>\n",
        cx + off, cy, h, wl, in + 2 * wl, h);
    put(o, "<geom name=\"bin_wall1\" class=\"static\" type=\"box\" pos=\"%.4f %.4f %.4f\" size=\"%.4f %.4f %.4f\" rgba=\".2 .3 .6 1\"/>\n",
        cx - off, cy, h, wl, in + 2 * wl, h);
    put(o, "<geom name=\"bin_wall2\" class=\"static\" type=\"box\" pos=\"%.4f %.4f %.4f\" size=\"%.4f %.4f %.4f\" rgba=\".2 .3 .6 1\"/>\n",
        cx, cy + off, h, in, wl, h);
    put(o, "<geom name=\"bin_wall3\" class=\"static\" type=\"box\" pos=\"%.4f %.4f %.4f\" size=\"%.4f %.4f %.4f\" rgba=\".2 .3 .6 1\"/>\n",
        cx, cy - off, h, in, wl, h);
}

static const char *const colors[] = {"0.85 0.3 0.25 1", "0.25 0.7 0.3 1", "0.9 0.75 0.2 1",
                                      "0.6 0.35 0.75 1", "0.3 0.65 0.85 1", "0.9 0.5 0.15 1",
                                      "0.95 0.95 0.95 1", "0.45 0.3 0.2 1", "0.2 0.2 0.25 1"};

static void objects(out *o, const sim_object *obj, int n)
{
    for (int i = 0; i < n; i++) {
        const sim_object *b = &obj[i];
        double sx = b->size[0], sy = b->size[1], sz = b->size[2], m = b->mass;
        put(o, "<body name=\"obj_%s\" pos=\"%.3f %.3f %.3f\">\n<freejoint name=\"obj_%s\"/>\n",
            b->name, 3.0 + 0.3 * i, 3.0, -0.74, b->name);
        put(o, "<inertial pos=\"0 0 %.4f\" mass=\"%.3f\" diaginertia=\"%.6g %.6g %.6g\"/>\n", sz / 2, m,
            m * (sy * sy + sz * sz) / 12, m * (sx * sx + sz * sz) / 12, m * (sx * sx + sy * sy) / 12);
        put(o, "<geom name=\"obj_%s\" class=\"object\" type=\"mesh\" mesh=\"mesh_%s\" group=\"%d\" "
               "rgba=\"%s\"/>\n</body>\n", b->name, b->name, SIM_MESH_GROUP, colors[i % 9]);
    }
}

size_t sim_mjcf(const sim_object *obj, int n, char *buf, size_t cap)
{
    out o = {buf, cap, 0, 0};
    put(&o, "<mujoco model=\"ur5e_workcell\">\n<compiler angle=\"radian\" inertiafromgeom=\"false\"/>\n");
    /* multiccd: several contact points between convex shapes (mesh on table), or flat-bottomed
     * objects rock on MPR's single point and walk across the table */
    /* elliptic friction cones with impratio 10: friction grasps hold without the slow creep of
     * MuJoCo's soft pyramidal contacts */
    put(&o, "<option timestep=\"%g\" integrator=\"Euler\" cone=\"elliptic\" impratio=\"10\" gravity=\"0 0 -9.81\">"
            "<flag multiccd=\"enable\"/></option>\n", SIM_TIMESTEP_S);
    put(&o, "<size njmax=\"3000\" nconmax=\"1000\"/>\n");
    put(&o, "<default>\n<default class=\"arm\"><geom contype=\"2\" conaffinity=\"0\" rgba=\".55 .6 .7 1\"/></default>\n"
            "<default class=\"static\"><geom contype=\"1\" conaffinity=\"3\"/></default>\n"
            "<default class=\"object\"><geom contype=\"1\" conaffinity=\"3\" friction=\"1.2 0.01 0.001\" "
            "condim=\"4\"/></default>\n</default>\n<asset>\n");
    for (int i = 0; i < n; i++)
        put(&o, "<mesh name=\"mesh_%s\" file=\"%s\"/>\n", obj[i].name, obj[i].stl);
    put(&o, "</asset>\n<worldbody>\n<light pos=\"0.5 0 2\" dir=\"0 0 -1\"/>\n");
    put(&o, "<geom name=\"floor\" class=\"static\" type=\"plane\" pos=\"0 0 -0.75\" size=\"6 6 0.1\" rgba=\".5 .5 .5 1\"/>\n");
    put(&o, "<geom name=\"table\" class=\"static\" type=\"box\" pos=\"%.4f %.4f %.4f\" size=\"%.4f %.4f %.4f\" rgba=\".75 .6 .45 1\"/>\n",
        ROBOT_WC_TABLE_CX, ROBOT_WC_TABLE_CY, ROBOT_WC_TABLE_TOP_Z - ROBOT_WC_TABLE_HZ, ROBOT_WC_TABLE_HX,
        ROBOT_WC_TABLE_HY, ROBOT_WC_TABLE_HZ);
    bin(&o);
    arm(&o);
    objects(&o, obj, n);
    put(&o, "</worldbody>\n<contact><exclude body1=\"world\" body2=\"link1\"/></contact>\n<actuator>\n");
    for (int i = 0; i < ROBOT_UR5E_DOF; i++)
        put(&o, "<motor name=\"m%d\" joint=\"j%d\" ctrllimited=\"true\" ctrlrange=\"%g %g\"/>\n", i + 1, i + 1,
            -robot_ur5e_torque_max[i], robot_ur5e_torque_max[i]);
    for (int s = 0; s < 2; s++)
        put(&o, "<position name=\"f%d\" joint=\"finger%d\" kp=\"1000\" ctrllimited=\"true\" ctrlrange=\"0 %.4f\" "
                "forcelimited=\"true\" forcerange=\"-40 40\"/>\n", s, s, HDP_GRIPPER_OPEN_MAX / 2);
    put(&o, "</actuator>\n</mujoco>\n");
    return o.overflow ? 0 : o.len;
}
