// Ray casts against the objects' meshes through the dataset renderer's
// triangle BVH (tools/dataset/bvh.hpp): MuJoCo 2.2's mj_ray tests every face
// of a mesh whose bounding sphere a ray meets, which is far too slow for a
// depth camera over table-top meshes of thousands of faces.
extern "C" {
#include "sim.h"
}

#include "../tools/dataset/bvh.hpp"

#include <cmath>
#include <memory>
#include <new>
#include <vector>

struct sim_mesh_rays {
    std::vector<int> geoms;                // mesh geoms, indexed like the trees
    std::vector<std::unique_ptr<mesh>> meshes;
    std::vector<std::unique_ptr<bvh>> trees;
};

extern "C" sim_mesh_rays *sim_mesh_rays_create(const mjModel *m)
{
    auto *r = new (std::nothrow) sim_mesh_rays();
    if (!r)
        return nullptr;
    for (int g = 0; g < m->ngeom; g++) {
        if (m->geom_type[g] != mjGEOM_MESH || m->geom_group[g] != SIM_MESH_GROUP)
            continue;
        int id = m->geom_dataid[g];
        auto me = std::make_unique<mesh>();
        const float *v = m->mesh_vert + 3 * m->mesh_vertadr[id];
        const int *f = m->mesh_face + 3 * m->mesh_faceadr[id];
        me->v.assign(v, v + 3 * m->mesh_vertnum[id]);
        me->tri.assign(f, f + 3 * m->mesh_facenum[id]);
        r->trees.push_back(std::make_unique<bvh>(*me));
        r->meshes.push_back(std::move(me));
        r->geoms.push_back(g);
    }
    return r;
}

extern "C" void sim_mesh_rays_free(sim_mesh_rays *r) { delete r; }

// The nearest mesh hit along dir from origin closer than *dist (or any, when
// *dist < 0): updates *dist, *geom and the world-frame normal.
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
