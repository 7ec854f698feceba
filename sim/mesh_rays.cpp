// Ray casts for the depth camera, two ways over the same geoms:
// - the reference (today's BVH): mj_ray for the work cell's primitives, and
//   for the objects' meshes the dataset renderer's triangle BVH
//   (libhdp/sensor/bvh.hpp); MuJoCo 2.2's mj_ray tests every face of a mesh
//   whose bounding sphere a ray meets, far too slow for a camera;
// - Embree 3 (the default): one scene of every geom mj_ray would see, the
//   primitives as user geometries intersected by MuJoCo's own mju_rayGeom
//   (exact, as mj_ray), the meshes as instances of one triangle scene each,
//   moved every frame.
extern "C" {
#include "sim.h"
}

#include "bvh.hpp"

#include <embree3/rtcore.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <new>
#include <vector>

using namespace hdp_geometry; // mesh, bvh, the catalogue (libhdp/sensor)

namespace {
const mjtByte CAMERA_GROUPS[mjNGROUP] = {1, 1, 1, 0, 1, 1}; // mj_ray's groups: not the object meshes

enum { STATIC, INSTANCE, USER }; // world-space triangles; moved by the geom's pose; mju_rayGeom

// The user data of a primitive: the caster and its MuJoCo geom.
struct prim_data {
    const sim_mesh_rays *r;
    int g;
};

// The extended context of a cast: the double-precision origin and the unit
// directions [n][3], indexed by each ray's id.
struct ray_ctx {
    RTCIntersectContext ctx;
    const double *origin, *dirs;
};
const unsigned PACKET = 8; // rays per rtcIntersect8: consecutive pixels of a row
} // namespace

struct sim_mesh_rays {
    // the reference: mesh geoms of SIM_MESH_GROUP, indexed like the trees
    std::vector<int> geoms;
    std::vector<std::unique_ptr<mesh>> meshes;
    std::vector<std::unique_ptr<bvh>> trees;
    // Embree
    RTCDevice device = nullptr;
    RTCScene scene = nullptr;
    std::vector<RTCScene> mesh_scenes;
    std::vector<int> geom_of;          // Embree geometry id -> MuJoCo geom
    std::vector<int> mesh_of;          // Embree geometry id -> index into meshes, -1 for a primitive
    std::vector<char> kind;            // Embree geometry id -> STATIC, INSTANCE or USER
    std::vector<std::unique_ptr<mesh>> flats; // boxes' and planes' triangles
    std::vector<prim_data> prims;      // reserved for every geom: never reallocated
    const mjModel *m = nullptr;
    const mjData *d = nullptr;         // the data of the last update
    ~sim_mesh_rays()
    {
        for (RTCScene s : mesh_scenes)
            rtcReleaseScene(s);
        if (scene)
            rtcReleaseScene(scene);
        if (device)
            rtcReleaseDevice(device);
    }
};

namespace {
// What mj_ray(m, d, ., ., CAMERA_GROUPS, 1, -1, .) skips (its ray_eliminate).
bool invisible(const mjModel *m, int g)
{
    int mat = m->geom_matid[g], group = m->geom_group[g];
    if ((mat < 0 && m->geom_rgba[4 * g + 3] == 0) || (mat >= 0 && m->mat_rgba[4 * mat + 3] == 0))
        return true;
    group = group < 0 ? 0 : group >= mjNGROUP ? mjNGROUP - 1 : group;
    return !CAMERA_GROUPS[group];
}

void prim_bounds(const RTCBoundsFunctionArguments *a)
{
    const prim_data *p = static_cast<const prim_data *>(a->geometryUserPtr);
    const sim_mesh_rays *r = p->r;
    const int g = p->g;
    const mjtNum *c = r->d->geom_xpos + 3 * g, *R = r->d->geom_xmat + 9 * g, *s = r->m->geom_size + 3 * g;
    double half[3]; // an axis-aligned box around the geom: capsules and cylinders along their z
    for (int i = 0; i < 3; i++) {
        double ax = std::fabs(R[3 * i + 2]);
        switch (r->m->geom_type[g]) {
        case mjGEOM_CAPSULE:
            half[i] = ax * s[1] + s[0];
            break;
        case mjGEOM_CYLINDER:
            half[i] = ax * s[1] + std::sqrt(std::max(0.0, 1 - ax * ax)) * s[0];
            break;
        case mjGEOM_ELLIPSOID:
            half[i] = std::fabs(R[3 * i]) * s[0] + std::fabs(R[3 * i + 1]) * s[1] + ax * s[2];
            break;
        default:
            half[i] = r->m->geom_rbound[g];
        }
        half[i] += 1e-4; // float rounding
    }
    RTCBounds *b = a->bounds_o;
    b->lower_x = float(c[0] - half[0]);
    b->lower_y = float(c[1] - half[1]);
    b->lower_z = float(c[2] - half[2]);
    b->upper_x = float(c[0] + half[0]);
    b->upper_y = float(c[1] + half[1]);
    b->upper_z = float(c[2] + half[2]);
}

void prim_intersect(const RTCIntersectFunctionNArguments *a)
{
    const prim_data *p = static_cast<const prim_data *>(a->geometryUserPtr);
    const sim_mesh_rays *r = p->r;
    const int g = p->g;
    const ray_ctx *rc = reinterpret_cast<const ray_ctx *>(a->context);
    RTCRayN *ray = RTCRayHitN_RayN(a->rayhit, a->N);
    RTCHitN *hit = RTCRayHitN_HitN(a->rayhit, a->N);
    for (unsigned i = 0; i < a->N; i++) {
        if (!a->valid[i])
            continue;
        const double *dir = rc->dirs + 3 * size_t(RTCRayN_id(ray, a->N, i));
        mjtNum x = mju_rayGeom(r->d->geom_xpos + 3 * g, r->d->geom_xmat + 9 * g, r->m->geom_size + 3 * g,
                               rc->origin, dir, r->m->geom_type[g]);
        if (x < 0 || float(x) >= RTCRayN_tfar(ray, a->N, i))
            continue;
        RTCRayN_tfar(ray, a->N, i) = float(x);
        RTCHitN_geomID(hit, a->N, i) = a->geomID;
        RTCHitN_primID(hit, a->N, i) = 0;
        RTCHitN_instID(hit, a->N, i, 0) = RTC_INVALID_GEOMETRY_ID;
    }
}

// A committed triangle geometry over me's vertices and triangles (shared, not copied).
RTCGeometry triangles(sim_mesh_rays *r, const mesh &me)
{
    RTCGeometry tri = rtcNewGeometry(r->device, RTC_GEOMETRY_TYPE_TRIANGLE);
    rtcSetSharedGeometryBuffer(tri, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, me.v.data(), 0, 3 * sizeof(float),
                               me.v.size() / 3);
    rtcSetSharedGeometryBuffer(tri, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, me.tri.data(), 0,
                               3 * sizeof(uint32_t), me.tri.size() / 3);
    rtcCommitGeometry(tri);
    return tri;
}

// Attaches geom to the world scene (and releases it) as geom g's entity of this kind.
void attach(sim_mesh_rays *r, RTCGeometry geom, int g, int mesh_index, int kind)
{
    unsigned eid = rtcAttachGeometry(r->scene, geom);
    rtcReleaseGeometry(geom);
    r->geom_of.resize(eid + 1, -1);
    r->mesh_of.resize(eid + 1, -1);
    r->kind.resize(eid + 1, STATIC);
    r->geom_of[eid] = g;
    r->mesh_of[eid] = mesh_index;
    r->kind[eid] = kind;
}

// An instance of a scene of triangles (v [k][3], in the geom's frame) for geom
// g; mesh: the index of its mesh in r->meshes, or -1 (a box, a plane).
void add_triangles(sim_mesh_rays *r, int g, const mesh &me, int mesh_index)
{
    RTCScene s = rtcNewScene(r->device);
    RTCGeometry tri = triangles(r, me);
    rtcAttachGeometry(s, tri);
    rtcReleaseGeometry(tri);
    rtcCommitScene(s);
    r->mesh_scenes.push_back(s);
    RTCGeometry inst = rtcNewGeometry(r->device, RTC_GEOMETRY_TYPE_INSTANCE);
    rtcSetGeometryInstancedScene(inst, s);
    attach(r, inst, g, mesh_index, INSTANCE);
}

// The same in world coordinates (m's pose of g: a static geom never moves).
void add_static(sim_mesh_rays *r, const mjModel *m, int g, mesh &me)
{
    const mjtNum *c = m->geom_pos + 3 * g;
    mjtNum R[9];
    mju_quat2Mat(R, m->geom_quat + 4 * g);
    for (size_t k = 0; k < me.v.size(); k += 3) {
        double l[3] = {me.v[k], me.v[k + 1], me.v[k + 2]};
        for (int a = 0; a < 3; a++)
            me.v[k + size_t(a)] = float(c[a] + R[3 * a] * l[0] + R[3 * a + 1] * l[1] + R[3 * a + 2] * l[2]);
    }
    attach(r, triangles(r, me), g, -1, STATIC);
}

void add_mesh(sim_mesh_rays *r, const mjModel *m, int g)
{
    int id = m->geom_dataid[g];
    auto me = std::make_unique<mesh>();
    const float *v = m->mesh_vert + 3 * m->mesh_vertadr[id];
    const int *f = m->mesh_face + 3 * m->mesh_faceadr[id];
    me->v.assign(v, v + 3 * m->mesh_vertnum[id]);
    me->tri.assign(f, f + 3 * m->mesh_facenum[id]);
    add_triangles(r, g, *me, int(r->meshes.size()));
    if (m->geom_group[g] == SIM_MESH_GROUP) {
        r->trees.push_back(std::make_unique<bvh>(*me));
        r->geoms.push_back(g);
    }
    r->meshes.push_back(std::move(me));
}

// A box (its 12 triangles) or a plane (2; an unbounded one PLANE_HALF_M wide):
// flat faces, exact as triangles. Hits carry no normal, like mj_ray's.
const float PLANE_HALF_M = 1000;
void add_flat(sim_mesh_rays *r, const mjModel *m, int g)
{
    auto me = std::make_unique<mesh>();
    const mjtNum *s = m->geom_size + 3 * g;
    if (m->geom_type[g] == mjGEOM_BOX) {
        for (int k = 0; k < 8; k++)
            for (int a = 0; a < 3; a++)
                me->v.push_back(float((k >> a & 1) ? s[a] : -s[a]));
        const uint32_t faces[6][4] = {{0, 2, 6, 4}, {1, 5, 7, 3}, {0, 4, 5, 1}, {2, 3, 7, 6}, {0, 1, 3, 2}, {4, 6, 7, 5}};
        for (const auto &q : faces)
            me->tri.insert(me->tri.end(), {q[0], q[1], q[2], q[0], q[2], q[3]});
    } else {
        float hx = s[0] > 0 ? float(s[0]) : PLANE_HALF_M, hy = s[1] > 0 ? float(s[1]) : PLANE_HALF_M;
        me->v = {-hx, -hy, 0, hx, -hy, 0, hx, hy, 0, -hx, hy, 0};
        me->tri = {0, 1, 2, 0, 2, 3};
    }
    if (m->body_weldid[m->geom_bodyid[g]] == 0) // static: in world coordinates, one level less to traverse
        add_static(r, m, g, *me);
    else
        add_triangles(r, g, *me, -1);
    r->flats.push_back(std::move(me));
}

void add_user(sim_mesh_rays *r, int g)
{
    RTCGeometry u = rtcNewGeometry(r->device, RTC_GEOMETRY_TYPE_USER);
    rtcSetGeometryUserPrimitiveCount(u, 1);
    r->prims.push_back(prim_data{r, g});
    rtcSetGeometryUserData(u, &r->prims.back());
    rtcSetGeometryBoundsFunction(u, prim_bounds, nullptr);
    rtcSetGeometryIntersectFunction(u, prim_intersect);
    rtcCommitGeometry(u);
    attach(r, u, g, -1, USER);
}
} // namespace

extern "C" sim_mesh_rays *sim_mesh_rays_create(const mjModel *m)
{
    auto *r = new (std::nothrow) sim_mesh_rays();
    if (!r)
        return nullptr;
    r->m = m;
    r->device = rtcNewDevice("threads=1"); // builds are small; the camera thread casts
    r->scene = r->device ? rtcNewScene(r->device) : nullptr;
    if (!r->scene) {
        delete r;
        return nullptr;
    }
    r->prims.reserve(size_t(m->ngeom));
    for (int g = 0; g < m->ngeom; g++) {
        bool object_mesh = m->geom_type[g] == mjGEOM_MESH && m->geom_group[g] == SIM_MESH_GROUP;
        if (!object_mesh && invisible(m, g))
            continue;
        int type = m->geom_type[g];
        if (type == mjGEOM_HFIELD) { // not cast by this camera
            delete r;
            return nullptr;
        }
        if (type == mjGEOM_MESH)
            add_mesh(r, m, g);
        else if (type == mjGEOM_BOX || type == mjGEOM_PLANE)
            add_flat(r, m, g);
        else
            add_user(r, g); // spheres, capsules, ellipsoids, cylinders: mju_rayGeom
    }
    return r;
}

extern "C" void sim_mesh_rays_free(sim_mesh_rays *r) { delete r; }

// The reference's mesh part: the nearest mesh hit along dir from origin closer
// than *dist (or any, when *dist < 0): updates *dist, *geom and the
// world-frame normal.
extern "C" void sim_mesh_rays_cast(const sim_mesh_rays *r, const mjModel *m, const mjData *d, const double origin[3],
                                   const double dir[3], double *dist, int *geom, double normal[3])
{
    for (size_t i = 0; i < r->geoms.size(); i++) {
        int g = r->geoms[i];
        const mjtNum *c = d->geom_xpos + 3 * g, *R = d->geom_xmat + 9 * g;
        double oc[3] = {c[0] - origin[0], c[1] - origin[1], c[2] - origin[2]};
        double along = oc[0] * dir[0] + oc[1] * dir[1] + oc[2] * dir[2];
        double off2 = oc[0] * oc[0] + oc[1] * oc[1] + oc[2] * oc[2] - along * along, rb = m->geom_rbound[g];
        if (along < -rb || off2 > rb * rb) // misses the bounding sphere
            continue;
        double lo[3], ld[3], t, n[3];
        for (int a = 0; a < 3; a++) { // into the geom frame: R^T (p - c)
            lo[a] = -(R[a] * oc[0] + R[3 + a] * oc[1] + R[6 + a] * oc[2]);
            ld[a] = R[a] * dir[0] + R[3 + a] * dir[1] + R[6 + a] * dir[2];
        }
        if (!r->trees[i]->cast(lo, ld, t, n) || (*dist >= 0 && t >= *dist))
            continue;
        *dist = t;
        *geom = g;
        for (int a = 0; a < 3; a++)
            normal[a] = R[3 * a] * n[0] + R[3 * a + 1] * n[1] + R[3 * a + 2] * n[2];
    }
}

// Moves the Embree scene to the poses of d (kinematics done).
extern "C" void sim_mesh_rays_update(sim_mesh_rays *r, const mjData *d)
{
    r->d = d;
    for (size_t e = 0; e < r->geom_of.size(); e++) {
        if (r->kind[e] == STATIC)
            continue;
        RTCGeometry geom = rtcGetGeometry(r->scene, unsigned(e));
        if (r->kind[e] == INSTANCE) {
            const mjtNum *c = d->geom_xpos + 3 * r->geom_of[e], *R = d->geom_xmat + 9 * r->geom_of[e];
            float xf[12]; // 3 x 4, row-major: [R | c]
            for (int i = 0; i < 3; i++) {
                for (int j = 0; j < 3; j++)
                    xf[4 * i + j] = float(R[3 * i + j]);
                xf[4 * i + 3] = float(c[i]);
            }
            rtcSetGeometryTransform(geom, 0, RTC_FORMAT_FLOAT3X4_ROW_MAJOR, xf);
        }
        rtcCommitGeometry(geom); // a primitive's bounds are read again
    }
    rtcCommitScene(r->scene);
}

// Embree: the nearest hit of every geom mj_ray and the reference's meshes see,
// for n rays from origin along the unit dirs [n][3]: dist (<= 0: none), geom
// (-1: none) and, for mesh hits, the world-frame face normal facing the ray
// (else 0 0 0).
namespace {
// The world-frame unit normal of mesh triangle prim of geom g, facing dir (as the BVH's).
void mesh_normal(const sim_mesh_rays *r, const mesh &me, unsigned prim, int g, const double dir[3], float out[3])
{
    const float *p0 = &me.v[3 * size_t(me.tri[3 * size_t(prim)])];
    const float *p1 = &me.v[3 * size_t(me.tri[3 * size_t(prim) + 1])];
    const float *p2 = &me.v[3 * size_t(me.tri[3 * size_t(prim) + 2])];
    double e1[3], e2[3], ln[3], wn[3];
    for (int a = 0; a < 3; a++) {
        e1[a] = double(p1[a]) - double(p0[a]);
        e2[a] = double(p2[a]) - double(p0[a]);
    }
    ln[0] = e1[1] * e2[2] - e1[2] * e2[1];
    ln[1] = e1[2] * e2[0] - e1[0] * e2[2];
    ln[2] = e1[0] * e2[1] - e1[1] * e2[0];
    const mjtNum *R = r->d->geom_xmat + 9 * g;
    for (int a = 0; a < 3; a++)
        wn[a] = R[3 * a] * ln[0] + R[3 * a + 1] * ln[1] + R[3 * a + 2] * ln[2];
    double len = std::sqrt(wn[0] * wn[0] + wn[1] * wn[1] + wn[2] * wn[2]);
    double sign = wn[0] * dir[0] + wn[1] * dir[1] + wn[2] * dir[2] > 0 ? -1.0 : 1.0;
    for (int a = 0; a < 3; a++)
        out[a] = float(wn[a] * sign / len);
}
} // namespace

// Embree: the nearest hit of every geom mj_ray and the reference's meshes see,
// for n rays from origin along the unit dirs [n][3]: dist (<= 0: none), geom
// (-1: none) and, for mesh hits, the world-frame face normal facing the ray
// (else 0 0 0).
extern "C" void sim_mesh_rays_cast_all(const sim_mesh_rays *r, const double origin[3], const double *dirs, size_t n,
                                       float *dist, int *geom, float *normal)
{
    ray_ctx rc;
    rtcInitIntersectContext(&rc.ctx);
    rc.ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT; // a camera's rays, in scan order
    rc.origin = origin;
    rc.dirs = dirs;
    for (size_t k0 = 0; k0 < n; k0 += PACKET) {
        alignas(32) RTCRayHit8 rh;
        alignas(32) int valid[PACKET];
        for (unsigned i = 0; i < PACKET; i++) {
            size_t k = k0 + i < n ? k0 + i : n - 1;
            valid[i] = k0 + i < n ? -1 : 0;
            rh.ray.org_x[i] = float(origin[0]);
            rh.ray.org_y[i] = float(origin[1]);
            rh.ray.org_z[i] = float(origin[2]);
            rh.ray.dir_x[i] = float(dirs[3 * k]);
            rh.ray.dir_y[i] = float(dirs[3 * k + 1]);
            rh.ray.dir_z[i] = float(dirs[3 * k + 2]);
            rh.ray.tnear[i] = 0;
            rh.ray.tfar[i] = INFINITY;
            rh.ray.time[i] = 0;
            rh.ray.mask[i] = 0xFFFFFFFF;
            rh.ray.id[i] = unsigned(k);
            rh.ray.flags[i] = 0;
            rh.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
            rh.hit.instID[0][i] = RTC_INVALID_GEOMETRY_ID;
        }
        rtcIntersect8(valid, r->scene, &rc.ctx, &rh);
        for (unsigned i = 0; i < PACKET && k0 + i < n; i++) {
            size_t k = k0 + i;
            float *nk = normal + 3 * k;
            nk[0] = nk[1] = nk[2] = 0;
            unsigned e = rh.hit.instID[0][i] != RTC_INVALID_GEOMETRY_ID ? rh.hit.instID[0][i] : rh.hit.geomID[i];
            if (e == RTC_INVALID_GEOMETRY_ID) {
                dist[k] = -1;
                geom[k] = -1;
                continue;
            }
            dist[k] = rh.ray.tfar[i];
            geom[k] = r->geom_of[e];
            if (r->mesh_of[e] >= 0)
                mesh_normal(r, *r->meshes[size_t(r->mesh_of[e])], rh.hit.primID[i], geom[k], dirs + 3 * k, nk);
        }
    }
}
