# The shared geometry beside the sensor model: mesh loading (tinyobjloader),
# the sweethome3d catalog (libzip) and the triangle BVH ray caster, as
# build/libhdp_geometry.a (C++17), used by the dataset builder
# (tools/dataset) and the sim (sim/: its camera and mesh export). The sensor
# model itself is build/libhdp_sensor.a (libhdp/features/module.mk).
GEOMETRY_SRCS     := libhdp/sensor/mesh.cpp libhdp/sensor/bvh.cpp libhdp/sensor/catalog.cpp
GEOMETRY_OBJS     := $(GEOMETRY_SRCS:%.cpp=$(BUILD)/%.o)
GEOMETRY_CXXFLAGS := $(shell pkg-config --cflags tinyobjloader libzip 2>/dev/null)
GEOMETRY_LIB      := $(BUILD)/libhdp_geometry.a

$(GEOMETRY_OBJS): CXXFLAGS_ALL += -O2 $(GEOMETRY_CXXFLAGS)

$(GEOMETRY_LIB): $(GEOMETRY_OBJS)
	@rm -f $@
	$(AR) rcs $@ $^

ALL_TARGETS += $(GEOMETRY_LIB)
