# Dataset, dictionary and bag-of-words tools (issue 3). See docs/dataset.md
# and docs/features.md.
DATASET_CXXFLAGS := $(PCL_CFLAGS) $(shell pkg-config --cflags tinyobjloader libzip 2>/dev/null)
DATASET_LIBS     := $(shell pkg-config --libs libzip 2>/dev/null) -lpthread

DATASET_OBJS   := $(addprefix $(BUILD)/tools/dataset/,views.o tsv.o)
DATASET_COMMON := $(DATASET_OBJS) $(GEOMETRY_LIB) # the shared geometry: libhdp/sensor/module.mk
$(DATASET_OBJS) $(BUILD)/tools/dataset/dataset.o $(BUILD)/tools/dataset/dict.o $(BUILD)/tools/dataset/bow.o: \
    CXXFLAGS_ALL += -O2 $(DATASET_CXXFLAGS)

HDP_DATASET := $(BUILD)/hdp-dataset
HDP_DICT    := $(BUILD)/hdp-dict
HDP_BOWTOOL := $(BUILD)/hdp-bow

$(HDP_DATASET): $(BUILD)/tools/dataset/dataset.o $(DATASET_COMMON) $(LIBHDP_FEATURES) $(LIBHDP_SENSOR)
	$(CXX) -o $@ $^ $(DATASET_LIBS) $(FEATURES_LIBS)

$(HDP_DICT): $(BUILD)/tools/dataset/dict.o $(BUILD)/tools/dataset/tsv.o $(LIBHDP_FEATURES)
	$(CXX) -o $@ $^ $(FEATURES_LIBS) -lpthread

$(HDP_BOWTOOL): $(BUILD)/tools/dataset/bow.o $(BUILD)/tools/dataset/tsv.o $(LIBHDP_FEATURES)
	$(CXX) -o $@ $^ $(FEATURES_LIBS) -lpthread

ALL_TARGETS += $(HDP_DATASET) $(HDP_DICT) $(HDP_BOWTOOL)

# The full default dataset, its dictionary (V = 90) and bags of words, in data/.
DATASET_DIR ?= data/views
DATASET_ARGS ?= --views 12 --seed 1 --jobs 2
DICT_WORDS ?= 90
.PHONY: dataset
dataset: deps $(HDP_DATASET) $(HDP_DICT) $(HDP_BOWTOOL)
	$(HDP_DATASET) --out $(DATASET_DIR) $(DATASET_ARGS)
	$(HDP_DICT) --manifest $(DATASET_DIR)/manifest.tsv --words $(DICT_WORDS) --out $(DATASET_DIR)/dict-$(DICT_WORDS).bin
	$(HDP_BOWTOOL) --manifest $(DATASET_DIR)/manifest.tsv --dict $(DATASET_DIR)/dict-$(DICT_WORDS).bin --out $(DATASET_DIR)/bow-$(DICT_WORDS).tsv
