# vsncal — top-level Makefile.
#
#   make              release binaries into build/bin/ (vsn-edge, vsncal, vsnsim)
#   make test         installs deps, builds with ASan+UBSan, runs every test
#   make demo         installs deps, simulates the paper8 scene and calibrates it
#   make bench        benchmarks; JSON under build/bench/, the table docs/results.md
#   make man          man pages (help2man) into build/man/man1/
#   make edge CROSS=aarch64-linux-gnu-   cross-builds the edge for ARM boards
#   make lint | format | install [PREFIX=/usr/local DESTDIR=] (binaries, man pages)
#
# Build modes (MODE=release|asan|debug): objects under build/<mode>/; the
# release binaries go to build/bin/, the others to build/<mode>/bin/.
# Every component adds its sources and targets in its own module.mk.

MODE ?= release
BUILD := build
# Parallel by default (one job per core) unless the caller chose -j.
ifeq ($(filter -j%,$(MAKEFLAGS)),)
  MAKEFLAGS += -j$(shell nproc 2>/dev/null || echo 2)
endif
CROSS ?=

# The build dependencies, checked once (sub-makes inherit VSN_DEPS_OK): a
# missing one stops here with one line saying what to install. deps, clean,
# format, and the goals that run deps first (test, demo, soak, fuzz) need none.
VSN_NODEPS_GOALS := deps clean format test demo soak fuzz
ifneq ($(VSN_DEPS_OK)$(filter-out $(VSN_NODEPS_GOALS),$(or $(MAKECMDGOALS),all)),)
ifndef VSN_DEPS_OK
  VSN_MISSING := $(shell sh tools/check_deps.sh \
    $(if $(CROSS),cross,$(if $(filter-out edge,$(or $(MAKECMDGOALS),all)),all,edge)))
  ifneq ($(VSN_MISSING),)
    $(error missing: $(VSN_MISSING) — run 'make deps' (Debian 12))
  endif
  export VSN_DEPS_OK := 1
endif
endif

ifneq ($(CROSS),)
  CROSS_ARCH := $(patsubst %-linux-gnu-,%,$(CROSS))
  OBJ := $(BUILD)/$(CROSS_ARCH)-$(MODE)
  BIN := $(OBJ)/bin
else ifeq ($(MODE),release)
  OBJ := $(BUILD)/release
  BIN := $(BUILD)/bin
else
  OBJ := $(BUILD)/$(MODE)
  BIN := $(OBJ)/bin
endif
GEN := $(BUILD)/gen

CC := $(CROSS)gcc
CXX := $(CROSS)g++
AR := $(CROSS)ar
ifeq ($(MODE),fuzz)
  # libFuzzer needs clang; every object is built with coverage instrumentation.
  CC := clang
  CXX := clang++
  AR := ar
endif

# ---- flags ------------------------------------------------------------------
WARN := -Wall -Wextra -Werror
DEPFLAGS = -MMD -MP
# -g1: line tables and function names, what a profiler or a sanitizer's
# stack trace needs; full -g made the builds 25-40 % slower (MODE=debug has
# it, for a debugger's variables)
ifeq ($(MODE),release)
  OPT := -O2 -g1
else ifeq ($(MODE),asan)
  OPT := -O1 -g1 -fno-omit-frame-pointer -fsanitize=address,undefined \
         -fno-sanitize-recover=undefined
else ifeq ($(MODE),debug)
  OPT := -O0 -g
else ifeq ($(MODE),fuzz)
  OPT := -O1 -g1 -fno-omit-frame-pointer -fsanitize=address,undefined,fuzzer-no-link \
         -fno-sanitize-recover=undefined
  # clang's warnings differ from gcc's; gcc's -Werror build is the gate.
  WARN := -Wall -Wextra
else
  $(error unknown MODE '$(MODE)': use release, asan, debug or fuzz)
endif

CPPFLAGS := -I$(GEN)/c -I$(GEN)/cpp -I. -D_GNU_SOURCE
CFLAGS := -std=c11 $(WARN) $(OPT) -pthread
CXXFLAGS := -std=c++17 $(WARN) $(OPT) -pthread
LDFLAGS := $(OPT) -pthread

# System libraries (headers as -isystem so their warnings are not ours).
LCM_CFLAGS := $(patsubst -I%,-isystem %,$(shell pkg-config --cflags lcm 2>/dev/null))
LCM_LIBS := $(shell pkg-config --libs lcm 2>/dev/null)
ifneq ($(CROSS),)
  ARM64_SYSROOT ?= /opt/vsncal/sysroot-arm64
  LCM_CFLAGS :=
  LCM_LIBS := -L$(ARM64_SYSROOT)/usr/lib/aarch64-linux-gnu \
              -Wl,-rpath,$(ARM64_SYSROOT)/usr/lib/aarch64-linux-gnu -llcm
endif
EIGEN_CFLAGS := -isystem /usr/include/eigen3
# Debian's Ceres ships a CMake config only; these are its link interface.
CERES_CFLAGS := $(EIGEN_CFLAGS)
CERES_LIBS := -lceres -lglog -lgflags
OPENCV_CFLAGS := $(patsubst -I%,-isystem %,$(shell pkg-config --cflags opencv4 2>/dev/null))
OPENCV_LIBS := -lopencv_calib3d -lopencv_imgcodecs -lopencv_imgproc -lopencv_features2d \
               -lopencv_flann -lopencv_core
CMOCKA_LIBS := -lcmocka

# Objects of sources: $(call objs_of,a.c b.cc) = $(OBJ)/a.c.o $(OBJ)/b.cc.o
objs_of = $(patsubst %,$(OBJ)/%.o,$(1))

# ---- generated LCM code ------------------------------------------------------
PROTO_LCM := $(sort $(wildcard proto/*.lcm))
PROTO_C := $(patsubst proto/%.lcm,$(GEN)/c/%.c,$(PROTO_LCM))
GEN_STAMP := $(GEN)/.stamp

$(GEN_STAMP): $(PROTO_LCM)
	@rm -rf $(GEN) && mkdir -p $(GEN)/c $(GEN)/cpp
	lcm-gen -c --c-cpath $(GEN)/c --c-hpath $(GEN)/c $(PROTO_LCM)
	lcm-gen -x --cpp-hpath $(GEN)/cpp $(PROTO_LCM)
	@touch $@
$(PROTO_C): $(GEN_STAMP)

# The message types for Python (package `vsn`, e.g. tools/examples/print_bodies.py),
# installed by `make install` into PYTHON_DIR.
PY_GEN_STAMP := $(GEN)/python/.stamp
$(PY_GEN_STAMP): $(PROTO_LCM) | $(GEN_STAMP)
	@mkdir -p $(GEN)/python
	lcm-gen -p --ppath $(GEN)/python $(PROTO_LCM)
	@touch $@
PYTHON_DIR ?= $(PREFIX)/lib/python3/dist-packages
INSTALL_EXTRA += install -d $(DESTDIR)$(PYTHON_DIR)/vsn; \
  install -m 0644 $(GEN)/python/vsn/*.py $(DESTDIR)$(PYTHON_DIR)/vsn/;

PROTO_LIB := $(OBJ)/libvsnproto.a
PROTO_OBJS := $(patsubst $(GEN)/c/%.c,$(OBJ)/gen/c/%.o,$(PROTO_C)) \
              $(call objs_of,$(wildcard proto/*.c))
$(OBJ)/gen/c/%.o: $(GEN)/c/%.c $(GEN_STAMP)
	@mkdir -p $(@D)
	$(CC) $(CPPFLAGS) $(LCM_CFLAGS) -std=c11 $(OPT) -pthread -w $(DEPFLAGS) -c $< -o $@
$(PROTO_LIB): $(PROTO_OBJS)
	@mkdir -p $(@D)
	$(AR) rcs $@ $^

# ---- the version: one string for every binary -----------------------------------
# VSN_VERSION_BASE plus `git describe` (commit, -dirty) when built from git.
# $(GEN)/c/vsn_version.h is rewritten only when the string changes, so a
# new commit rebuilds the three main objects and nothing else.
VSN_VERSION_BASE := 0.1
VSN_GIT_DESCRIBE := $(shell git describe --tags --always --dirty 2>/dev/null)
VSN_VERSION ?= $(VSN_VERSION_BASE)$(if $(VSN_GIT_DESCRIBE), ($(VSN_GIT_DESCRIBE)))
VERSION_H := $(GEN)/c/vsn_version.h
$(VERSION_H): FORCE | $(GEN_STAMP)
	@printf '#define VSN_VERSION "%s"\n' '$(VSN_VERSION)' >$@.new; \
	  if cmp -s $@.new $@; then rm -f $@.new; else mv $@.new $@; fi
FORCE:
.PHONY: FORCE

# ---- generic rules -----------------------------------------------------------
# Objects: $(OBJ)/<path>.o from <path>.c or <path>.cc. Each object waits for
# the generated headers (order-only) and tracks its own header dependencies.
$(OBJ)/%.c.o: %.c | $(GEN_STAMP)
	@mkdir -p $(@D)
	$(CC) $(CPPFLAGS) $(LCM_CFLAGS) $(CFLAGS) $(CFLAGS_$(notdir $*)) $(DEPFLAGS) -c $< -o $@

$(OBJ)/%.cc.o: %.cc | $(GEN_STAMP)
	@mkdir -p $(@D)
	$(CXX) $(CPPFLAGS) $(LCM_CFLAGS) $(CERES_CFLAGS) $(OPENCV_CFLAGS) $(CXXFLAGS) \
	  $(CXXFLAGS_$(notdir $*)) $(DEPFLAGS) -c $< -o $@

# Components register what they build here.
BINARIES :=
TESTS :=
TEST_SCRIPTS :=
BENCHES :=
LINT_C :=
LINT_CXX :=

include edge/module.mk
include host/module.mk
include tools/module.mk
include tests/module.mk

# ---- top-level targets -------------------------------------------------------
.DEFAULT_GOAL := all
.PHONY: all deps test test-build demo bench man lint format install clean edge fuzz fuzzers soak

all: $(BINARIES) $(PY_GEN_STAMP)

deps:
	@$(call TIMED,make deps:,bash tools/deps.sh)

# The README's test command: deps, an ASan+UBSan build of everything, the
# fuzzers (run on their corpora by a test), the release binaries and their man
# pages, every test.
# Each step prints its wall time ("make test: STEP N s"), so a run that is
# stopped part-way shows where the time went. $(call TIMED,LABEL,COMMAND)
TIMED = s=$$(date +%s); $(2) || exit 1; echo "$(1) $$(($$(date +%s) - s)) s"
test: deps
	@$(call TIMED,make test: asan build,$(MAKE) --no-print-directory MODE=asan test-build)
	@$(call TIMED,make test: fuzz build,$(MAKE) --no-print-directory MODE=fuzz fuzzers)
	@$(call TIMED,make test: release build,$(MAKE) --no-print-directory MODE=release all)
	@$(call TIMED,make test: man pages,$(MAKE) --no-print-directory MODE=release man)
	@$(call TIMED,make test: tests,bash tools/run_tests.sh $(BUILD)/asan)

# The README's demo: the paper8 scene simulated, calibrated, compared with the truth.
demo: deps
	@$(MAKE) --no-print-directory MODE=release all
	@bash tools/demo.sh $(BUILD)

# Soak: the live-capture load test for SOAK_SECONDS (32 cameras at 100 Hz,
# ~30 blobs each), printing the capture's resident memory once a second.
SOAK_SECONDS ?= 600
soak: deps
	@$(MAKE) --no-print-directory MODE=release all
	@VSN_BIN=$(CURDIR)/$(BUILD)/bin VSN_LOAD_FRAMES=$$(($(SOAK_SECONDS) * 100)) \
	  bash tests/host/test_load.sh
	@VSN_BIN=$(CURDIR)/$(BUILD)/bin SOAK_SECONDS=$(SOAK_SECONDS) \
	  bash tests/host/soak_calib_monitor.sh

# libFuzzer targets (tests/fuzz/): `make fuzz` runs each for FUZZ_SECONDS.
FUZZ_SECONDS ?= 120
fuzz: deps
	@$(MAKE) --no-print-directory MODE=fuzz fuzzers
	@bash tools/run_fuzz.sh $(BUILD)/fuzz $(FUZZ_SECONDS)

test-build: $(BINARIES) $(TESTS) $(PY_GEN_STAMP)
	@mkdir -p $(OBJ)
	@printf '%s\n' $(TESTS) > $(OBJ)/tests.list
	@printf '%s\n' $(TEST_SCRIPTS) > $(OBJ)/test_scripts.list

clean:
	rm -rf $(BUILD)

ALL_C := $(shell git ls-files '*.c' '*.h' 2>/dev/null)
ALL_CXX := $(shell git ls-files '*.cc' '*.hpp' 2>/dev/null)
format:
	clang-format -i $(ALL_C) $(ALL_CXX)

LINT_EDGE_C = $(filter %.c,$(filter edge/%,$(ALL_C)))
LINT_HOST_CXX = $(filter %.cc,$(filter host/%,$(ALL_CXX)))
CPPCHECK := cppcheck --quiet --error-exitcode=1 --enable=warning,performance,portability \
  --inline-suppr --suppress=missingIncludeSystem
lint: | $(GEN_STAMP)
	clang-format --dry-run -Werror $(ALL_C) $(ALL_CXX)
	$(if $(LINT_EDGE_C),$(CPPCHECK) --std=c11 -I$(GEN)/c $(LINT_EDGE_C))
	$(if $(LINT_HOST_CXX),$(CPPCHECK) --std=c++17 --language=c++ -I. -I$(GEN)/cpp $(LINT_HOST_CXX))
	@echo "lint: clean"

PREFIX ?= /usr/local
DESTDIR ?=
# The binaries are installed stripped (the build keeps -g for debugging).
install: all
	install -d $(DESTDIR)$(PREFIX)/bin
	install -s --strip-program=$(CROSS)strip -m 0755 $(BINARIES) $(DESTDIR)$(PREFIX)/bin/
	$(INSTALL_EXTRA)

-include $(shell find $(OBJ) -name '*.d' 2>/dev/null)
