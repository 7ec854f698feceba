# Tests of the perception part (issue 3): features, PCD files, depth sensor, dataset tools.
FEATURES_TEST_CXXFLAGS := $(PCL_CFLAGS) $(shell pkg-config --cflags tinyobjloader libzip 2>/dev/null)
FEATURES_TEST_LIBS := $(shell pkg-config --libs pcl_io 2>/dev/null)

$(BUILD)/tests/features/%.o: CXXFLAGS_ALL += -Itools/dataset $(FEATURES_TEST_CXXFLAGS) -Wno-deprecated-declarations -DHDP_BUILD_DIR='"$(BUILD)"'

$(BUILD)/tests/features/test_features: $(BUILD)/tests/features/test_features.o $(DATASET_COMMON) $(LIBHDP_FEATURES) $(LIBHDP_SENSOR)
	$(CXX) -o $@ $^ $(DATASET_LIBS) $(FEATURES_LIBS)

TEST_PROGS += $(BUILD)/tests/features/test_features

$(BUILD)/tests/features/test_depth_sensor: $(BUILD)/tests/features/test_depth_sensor.o $(LIBHDP_SENSOR)
	$(CC) -o $@ $^ -lm

TEST_PROGS += $(BUILD)/tests/features/test_depth_sensor

$(BUILD)/tests/features/test_pcd: $(BUILD)/tests/features/test_pcd.o $(LIBHDP_FEATURES)
	$(CXX) -o $@ $^ $(FEATURES_TEST_LIBS) $(FEATURES_LIBS)

TEST_PROGS += $(BUILD)/tests/features/test_pcd

# runs build/hdp-dataset, so it depends on it
$(BUILD)/tests/features/test_dataset: $(BUILD)/tests/features/test_dataset.o $(DATASET_COMMON) $(LIBHDP_FEATURES) $(LIBHDP_SENSOR) | $(HDP_DATASET)
	$(CXX) -o $@ $(filter-out $(HDP_DATASET),$^) $(DATASET_LIBS) $(FEATURES_LIBS)

TEST_PROGS += $(BUILD)/tests/features/test_dataset
