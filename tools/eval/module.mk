# The evaluation (issue 7): build/hdp-eval-offline (cross-validation, sweep)
# and build/hdp-eval-open-ended (the simulated teacher, 10 experiments per
# method); `make results` writes docs/results.md from the default dataset.
# See docs/evaluation.md.
EVAL_LIB_OBJS := $(addprefix $(BUILD)/tools/eval/,evaldata.o folds.o outpaths.o peer.o)
EVAL_OFFLINE  := $(BUILD)/hdp-eval-offline
EVAL_OPEN     := $(BUILD)/hdp-eval-open-ended
EVAL_OPENSET  := $(BUILD)/hdp-eval-open-set
# The teacher's library (its protocol, learners and BoW file reader) and the
# messages, without the recognizer.
EVAL_CFLAGS   := -D_GNU_SOURCE $(LCMTYPES_CFLAGS) -Itools/eval $(TEACHER_CFLAGS)
EVAL_LIBS     := $(LIBTEACHER) $(LIBHDPMSG) $(LIBHDP_FEATURES) $(LIBHDP) $(AUTH_LIBS) $(LCM_LIBS) $(FEATURES_LIBS) -lpthread -lm

EVAL_OBJS := $(EVAL_LIB_OBJS) $(BUILD)/tools/eval/offline.o $(BUILD)/tools/eval/open_ended.o \
    $(BUILD)/tools/eval/open_set.o
$(EVAL_OBJS): CFLAGS_ALL += $(EVAL_CFLAGS)
$(EVAL_OBJS): | $(LCMTYPES_STAMP)

$(EVAL_OFFLINE): $(BUILD)/tools/eval/offline.o $(EVAL_LIB_OBJS) $(LIBTEACHER) $(LIBHDPMSG) $(LIBHDP_FEATURES) $(LIBHDP) $(AUTH_LIB)
	$(CXX) -o $@ $(filter %.o,$^) $(EVAL_LIBS)

$(EVAL_OPEN): $(BUILD)/tools/eval/open_ended.o $(EVAL_LIB_OBJS) $(LIBTEACHER) $(LIBHDPMSG) $(LIBHDP_FEATURES) $(LIBHDP) $(AUTH_LIB)
	$(CXX) -o $@ $(filter %.o,$^) $(EVAL_LIBS)

# hdp-eval-open-set: unknown-detection with classes held out (docs/evaluation.md).
$(EVAL_OPENSET): $(BUILD)/tools/eval/open_set.o $(EVAL_LIB_OBJS) $(LIBTEACHER) $(LIBHDPMSG) $(LIBHDP_FEATURES) $(LIBHDP) $(AUTH_LIB)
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

# Unknown detection (docs/results.md, "Open-set answers"): the threshold
# chosen on seeds 101-103 and the first half of the classes, then reported
# on seeds 1-3 and the other half at the shipped HDP_NOVELTY_THRESHOLD (0.8509);
# the confidence (HDP_CONFIDENCE_*) fitted on the same selection runs.
OPEN_SET_FOLDS_RUN ?= 3
.PHONY: open-set
open-set: $(EVAL_OPENSET)
	@[ -f data/views/manifest.tsv ] || $(MAKE) --no-print-directory dataset
	$(EVAL_OPENSET) --input data/views/manifest.tsv --work $(BUILD)/eval/work --seed 101 --runs 3 \
	    --folds-run $(OPEN_SET_FOLDS_RUN) --pool first --json $(BUILD)/eval/open_set_selection.json
	$(EVAL_OPENSET) --input data/views/manifest.tsv --work $(BUILD)/eval/work --seed 1 --runs 3 \
	    --folds-run $(OPEN_SET_FOLDS_RUN) --pool second --threshold 0.8509 --json bench/out/openset.json
