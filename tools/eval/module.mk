# The evaluation (issue 7): build/hdp-eval-offline (cross-validation, sweep)
# and build/hdp-eval-open-ended (the simulated teacher, 10 experiments per
# method); `make results` writes docs/results.md from the default dataset.
# See docs/evaluation.md.
EVAL_LIB_OBJS := $(addprefix $(BUILD)/tools/eval/,evaldata.o folds.o outpaths.o peer.o)
EVAL_OFFLINE  := $(BUILD)/hdp-eval-offline
EVAL_OPEN     := $(BUILD)/hdp-eval-open-ended
EVAL_OPENSET  := $(BUILD)/hdp-eval-open-set
EVAL_CFLAGS   := $(REC_CFLAGS) -Itools/eval $(TEACHER_CFLAGS)
EVAL_LIBS     := $(LIBTEACHER) $(REC_LIBS) -lpthread -lm

EVAL_OBJS := $(EVAL_LIB_OBJS) $(BUILD)/tools/eval/offline.o $(BUILD)/tools/eval/open_ended.o \
    $(BUILD)/tools/eval/open_set.o
$(EVAL_OBJS): CFLAGS_ALL += $(EVAL_CFLAGS)
$(EVAL_OBJS): | $(LCMTYPES_STAMP)

$(EVAL_OFFLINE): $(BUILD)/tools/eval/offline.o $(EVAL_LIB_OBJS) $(LIBTEACHER) $(LIBREC) $(LIBHDPMSG) $(LIBHDP_FEATURES) $(LIBHDP)
	$(CXX) -o $@ $(filter %.o,$^) $(EVAL_LIBS)

$(EVAL_OPEN): $(BUILD)/tools/eval/open_ended.o $(EVAL_LIB_OBJS) $(LIBTEACHER) $(LIBREC) $(LIBHDPMSG) $(LIBHDP_FEATURES) $(LIBHDP)
	$(CXX) -o $@ $(filter %.o,$^) $(EVAL_LIBS)

# hdp-eval-open-set: unknown-detection with classes held out (docs/evaluation.md).
$(EVAL_OPENSET): $(BUILD)/tools/eval/open_set.o $(EVAL_LIB_OBJS) $(LIBTEACHER) $(LIBREC) $(LIBHDPMSG) $(LIBHDP_FEATURES) $(LIBHDP)
	$(CXX) -o $@ $(filter %.o,$^) $(EVAL_LIBS)

ALL_TARGETS += $(EVAL_OFFLINE) $(EVAL_OPEN) $(EVAL_OPENSET)

# docs/results.md from the default dataset (renders it first when data/views is missing).
.PHONY: results
results: $(EVAL_OFFLINE) $(EVAL_OPEN) $(HDP_DICT) $(HDP_BOWTOOL)
	@[ -f data/views/manifest.tsv ] || $(MAKE) --no-print-directory dataset
	BUILD=$(BUILD) tools/eval/results.sh

# The learner study of docs/core.md, on the selection seeds (tools/eval/study.sh).
.PHONY: study
study: $(EVAL_OFFLINE) $(EVAL_OPEN) $(HDP_DICT) $(HDP_BOWTOOL)
	@[ -f data/views/manifest.tsv ] || $(MAKE) --no-print-directory dataset
	BUILD=$(BUILD) tools/eval/study.sh
