# libFuzzer targets, built in MODE=fuzz (clang, ASan+UBSan, coverage):
#   make MODE=fuzz fuzzers   builds them into build/fuzz/fuzz/
#   make fuzz                runs each for FUZZ_SECONDS (tools/run_fuzz.sh)
# tests/fuzz/test_fuzz_corpus.sh (in make test) replays every corpus and
# regression input and fuzzes each target for a few seconds.
# A fuzzer links only the objects it needs, listed in FUZZ_OBJS_<name>.
FUZZ_OUT := $(OBJ)/fuzz
FUZZ_NAMES := $(sort $(basename $(notdir $(wildcard tests/fuzz/fuzz_*.c tests/fuzz/fuzz_*.cc))))
FUZZERS := $(addprefix $(FUZZ_OUT)/,$(FUZZ_NAMES))

FUZZ_OBJS_fuzz_lcm := $(PROTO_OBJS)
FUZZ_LIBS_fuzz_lcm := $(LCM_LIBS)
FUZZ_OBJS_fuzz_dataset := $(call objs_of,host/lib/dataset/dataset.cc host/lib/camera/camera.cc host/lib/util/io_util.cc host/lib/util/yaml_util.cc)
FUZZ_LIBS_fuzz_dataset := $(OPENCV_LIBS)
-include $(wildcard tests/fuzz/fuzz_*.mk)

fuzz_src = $(firstword $(wildcard tests/fuzz/$(1).c tests/fuzz/$(1).cc))
.SECONDEXPANSION:
$(FUZZERS): $(FUZZ_OUT)/%: $$(call objs_of,$$(call fuzz_src,%)) $$(FUZZ_OBJS_%)
	@mkdir -p $(@D)
	$(CXX) $(OPT) -fsanitize=fuzzer $^ $(FUZZ_LIBS_$*) -lm -pthread -o $@

ifeq ($(MODE),fuzz)
fuzzers: $(FUZZERS)
	@printf '%s\n' $(FUZZERS) > $(OBJ)/fuzzers.list
else
fuzzers:
	@echo "fuzzers are built with MODE=fuzz (make MODE=fuzz fuzzers)"; exit 1
endif

FUZZ_OBJS_fuzz_blobs := $(call objs_of,edge/blobs.c)
FUZZ_OBJS_fuzz_wand_id := $(call objs_of,host/lib/calib/wand_id.cc host/lib/camera/camera.cc host/lib/util/io_util.cc \
                            host/lib/util/yaml_util.cc host/lib/dataset/dataset.cc)
FUZZ_LIBS_fuzz_wand_id := $(OPENCV_LIBS)

FUZZ_OBJS_fuzz_calibration := $(call objs_of,host/lib/io/calibration_io.cc host/lib/camera/camera.cc \
                                host/lib/util/io_util.cc host/lib/util/yaml_util.cc)
FUZZ_LIBS_fuzz_calibration := $(OPENCV_LIBS)
FUZZ_OBJS_fuzz_event_log := $(call objs_of,host/lib/io/event_log.cc)

FUZZ_OBJS_fuzz_rigid_body := $(PROTO_OBJS)
FUZZ_LIBS_fuzz_rigid_body := $(LCM_LIBS)

FUZZ_OBJS_fuzz_edge_config := $(PROTO_OBJS) $(call objs_of,edge/config.c edge/blobs.c)
FUZZ_LIBS_fuzz_edge_config := $(LCM_LIBS)
FUZZ_OBJS_fuzz_calib_status := $(PROTO_OBJS)
FUZZ_LIBS_fuzz_calib_status := $(LCM_LIBS)
