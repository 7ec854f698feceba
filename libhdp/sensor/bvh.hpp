// A bounding-volume hierarchy over a mesh's triangles, for ray casting.
#ifndef HDP_TOOLS_BVH_HPP
#define HDP_TOOLS_BVH_HPP

#include <cstdint>
#include <vector>

#include "mesh.hpp"

// The shared geometry of the dataset builder and the sim.
namespace hdp_geometry {

class bvh {
  public:
    explicit bvh(const mesh &m); // m must outlive the bvh
    // Nearest hit along the unit dir from origin: true, distance and the unit
    // face normal (facing the ray's origin).
    bool cast(const double origin[3], const double dir[3], double &dist, double normal[3]) const;

    // The hdp_depth_cast_fn adapter: user is a const bvh *.
    static int cast_cb(void *user, const double origin[3], const double dir[3], double *dist_m, double normal[3]);

  private:
    struct node {
        float lo[3], hi[3];
        uint32_t first, count; // leaf: triangles [first, first+count); inner: count 0, children first, first+1
    };
    const mesh &m_;
    std::vector<uint32_t> order_; // triangle ids in leaf order
    std::vector<node> nodes_;
    void build(uint32_t n, uint32_t first, uint32_t count, std::vector<float> &centroid);
    bool hit_triangle(uint32_t t, const double o[3], const double d[3], double &best) const;
};

} // namespace hdp_geometry

#endif
