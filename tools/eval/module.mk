# The evaluation (issue 7): build/hdp-eval-offline (cross-validation, sweep)
# and build/hdp-eval-open-ended (the simulated teacher, 10 experiments per
# method); `make results` writes docs/results.md from the default dataset.
# See docs/evaluation.md.
EVAL_LIB_OBJS := $(addprefix $(BUILD)/tools/eval/,evaldata.o folds.o outpaths.o peer.o)
EVAL_OFFLINE  := $(BUILD)/hdp-eval-offline
EVAL_OPEN     := $(BUILD)/hdp-eval-open-ended
# The teacher's library (its protocol, learners and BoW file reader) and the
# messages, without the recognizer.
EVAL_CFLAGS   := -D_GNU_SOURCE $(LCMTYPES_CFLAGS) -Itools/eval $(TEACHER_CFLAGS)
EVAL_LIBS     := $(LIBTEACHER) $(LIBHDPMSG) $(LIBHDP_FEATURES) $(LIBHDP) $(LCM_LIBS) $(FEATURES_LIBS) -lpthread -lm

EVAL_OBJS := $(EVAL_LIB_OBJS) $(BUILD)/tools/eval/offline.o $(BUILD)/tools/eval/open_ended.o
$(EVAL_OBJS): CFLAGS_ALL += $(EVAL_CFLAGS)
$(EVAL_OBJS): | $(LCMTYPES_STAMP)

$(EVAL_OFFLINE): $(BUILD)/tools/eval/offline.o $(EVAL_LIB_OBJS) $(LIBTEACHER) $(LIBHDPMSG) $(LIBHDP_FEATURES) $(LIBHDP)
	$(CXX) -o $@ $(filter %.o,$^) $(EVAL_LIBS)

$(EVAL_OPEN): $(BUILD)/tools/eval/open_ended.o $(EVAL_LIB_OBJS) $(LIBTEACHER) $(LIBHDPMSG) $(LIBHDP_FEATURES) $(LIBHDP)
	$(CXX) -o $@ $(filter %.o,$^) $(EVAL_LIBS)

ALL_TARGETS += $(EVAL_OFFLINE) $(EVAL_OPEN)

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
