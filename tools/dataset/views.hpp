// Camera poses around a table-top object and rendering of one view.
#ifndef HDP_TOOLS_VIEWS_HPP
#define HDP_TOOLS_VIEWS_HPP

#include <cstdint>
#include <string>
#include <vector>

#include "bvh.hpp"
#include "depth_sensor.h"

struct view_ranges {
    double dist_lo_m = 0.8, dist_hi_m = 1.2;  // camera to the object's centre
    double elev_lo_deg = 15, elev_hi_deg = 50; // above the table plane
};

struct viewpoint {
    double azimuth_deg, elevation_deg, distance_m;
};

// View j of n of an instance: azimuths spread evenly with a jitter, elevation
// and distance drawn uniformly; deterministic for (seed, key, j).
viewpoint pick_viewpoint(const view_ranges &r, uint64_t seed, uint64_t key, uint32_t j, uint32_t n);

// Renders the object (standing on z = 0, centred at the origin, height
// height_m) from vp: points in the camera frame (metres) into xyz.
void render_view(const hdp_depth_camera &cam, const hdp_geometry::bvh &tree, double height_m, const viewpoint &vp,
                 uint64_t frame, std::vector<float> &xyz);

// FNV-1a of a string: a stable key for an instance id.
uint64_t string_key(const std::string &s);

#endif
