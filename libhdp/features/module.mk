# The feature pipeline (issue 3): build/libhdp_features.a, C++17 over PCL 1.13
# and Eigen behind include/hdp/features.h; and the depth-sensor model,
# build/libhdp_sensor.a, plain C (libm) behind libhdp/sensor/depth_sensor.h, kept
# out of libhdp.a so the core stays dependency-free and the sim can link the
# sensor without PCL.
PCL_PKGS     := pcl_common pcl_features eigen3
PCL_CFLAGS   := $(shell pkg-config --cflags $(PCL_PKGS) 2>/dev/null)
PCL_LIBS     := $(shell pkg-config --libs $(PCL_PKGS) 2>/dev/null)
# What a program linking libhdp_features.a needs after it.
FEATURES_LIBS := $(PCL_LIBS) -lstdc++ -lm

FEATURES_SRCS := $(wildcard libhdp/features/*.cpp)
FEATURES_OBJS := $(FEATURES_SRCS:%.cpp=$(BUILD)/%.o)
LIBHDP_FEATURES := $(BUILD)/libhdp_features.a

# -O3 for the spin-image and nearest-word loops; PCL headers are noisy under -Wextra.
FEATURES_CXXFLAGS := -O3 -fno-math-errno -ffp-contract=off $(PCL_CFLAGS) -Wno-deprecated-declarations -Wno-maybe-uninitialized
$(FEATURES_OBJS): CXXFLAGS_ALL += $(FEATURES_CXXFLAGS)

$(LIBHDP_FEATURES): $(FEATURES_OBJS)
	@rm -f $@
	$(AR) rcs $@ $^

# Position-independent copy for the Python extension (bindings/python).
FEATURES_PIC_OBJS := $(FEATURES_SRCS:%.cpp=$(BUILD)/pic/%.o)
LIBHDP_FEATURES_PIC := $(BUILD)/pic/libhdp_features.a
$(FEATURES_PIC_OBJS): CXXFLAGS_ALL += $(FEATURES_CXXFLAGS)
$(BUILD)/pic/%.o: %.cpp
	@mkdir -p $(dir $@)
	$(CXX) $(CXXFLAGS_ALL) -fPIC -MMD -MP -c $< -o $@
$(LIBHDP_FEATURES_PIC): $(FEATURES_PIC_OBJS)
	@rm -f $@
	$(AR) rcs $@ $^

SENSOR_SRCS := $(wildcard libhdp/sensor/*.c)
SENSOR_OBJS := $(SENSOR_SRCS:%.c=$(BUILD)/%.o)
LIBHDP_SENSOR := $(BUILD)/libhdp_sensor.a

$(LIBHDP_SENSOR): $(SENSOR_OBJS)
	@rm -f $@
	$(AR) rcs $@ $^

ALL_TARGETS += $(LIBHDP_FEATURES) $(LIBHDP_SENSOR)

# The pipeline beside the core: features.h, libhdp_features.a, hdp-features.pc.
install: install-features
.PHONY: install-features
install-features: $(LIBHDP_FEATURES)
	install -d $(DESTDIR)$(PREFIX)/include/hdp $(DESTDIR)$(PREFIX)/lib/pkgconfig
	install -m 644 include/hdp/features.h $(DESTDIR)$(PREFIX)/include/hdp/
	install -m 644 $(LIBHDP_FEATURES) $(DESTDIR)$(PREFIX)/lib/
	sed -e 's|@PREFIX@|$(PREFIX)|g' libhdp/features/hdp-features.pc.in \
	    > $(DESTDIR)$(PREFIX)/lib/pkgconfig/hdp-features.pc
