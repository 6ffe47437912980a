# tools/: the simulator vsnsim (tools/vsnsim/*.cc but main.cc is libvsnsim.a,
# which host tests link to make scenes) and the benchmarks (tools/bench/).
SIM_SRCS := $(filter-out tools/vsnsim/main.cc,$(wildcard tools/vsnsim/*.cc))
SIM_LIB := $(OBJ)/libvsnsim.a
VSNSIM := $(BIN)/vsnsim

$(SIM_LIB): $(call objs_of,$(SIM_SRCS))
	@mkdir -p $(@D)
	$(AR) rcs $@ $^

ifneq ($(wildcard tools/vsnsim/main.cc),)
$(VSNSIM): $(OBJ)/tools/vsnsim/main.cc.o $(SIM_LIB) $(HOST_LIB) $(PROTO_LIB)
	@mkdir -p $(@D)
	$(CXX) $(LDFLAGS) $^ $(HOST_LIBS) -o $@
BINARIES += $(VSNSIM)
endif

# Benchmarks register themselves in tools/bench/*.mk (BENCHES += ...).
-include $(wildcard tools/bench/*.mk)

# `make bench` ends by writing docs/results.md from this run's JSON (rows of
# benchmarks that did not run say so); VSN_BENCH_FILTER=regex runs a subset.
bench:
	@$(MAKE) --no-print-directory MODE=release all $(BENCHES)
	@mkdir -p $(BUILD)/bench
	@printf "%s\n" $(BENCHES) > $(BUILD)/release/bench.list
	@status=0; bash tools/run_bench.sh $(BUILD) || status=$$?; \
	  python3 tools/bench/results_table.py $(BUILD)/bench docs/results.md || status=1; \
	  exit $$status

# The version string (Makefile: VERSION_H).
$(OBJ)/tools/vsnsim/main.cc.o: $(VERSION_H)

# Man pages of the three binaries, made by help2man from their --help and
# --version texts (vsncal's with every subcommand's --help: tools/man/), into
# build/man/man1/; `make install` installs them under $(PREFIX)/share/man/man1.
# Native builds only (help2man runs the binaries).
MAN_DIR := $(BUILD)/man/man1
MAN_PAGES := $(MAN_DIR)/vsncal.1 $(MAN_DIR)/vsnsim.1 $(MAN_DIR)/vsn-edge.1
MAN_NAME_vsncal := calibrate and track a network of synchronized IR cameras from a wand
MAN_NAME_vsnsim := simulate a network of IR cameras watching a wand, with ground truth
MAN_NAME_vsn-edge := camera-board program: IR marker blobs of every frame published on LCM
$(MAN_DIR)/%.1: $(BUILD)/bin/% tools/man/man_include.sh
	@mkdir -p $(@D)
	@bash tools/man/man_include.sh $< >$@.h2m
	help2man --no-info --no-discard-stderr --name='$(MAN_NAME_$*)' --include=$@.h2m \
	  --output=$@.partial $<
	@rm -f $@.h2m && mv $@.partial $@
.PHONY: man
ifeq ($(MODE)$(CROSS),release)
man: $(MAN_PAGES)
install: $(MAN_PAGES)
INSTALL_EXTRA += install -d $(DESTDIR)$(PREFIX)/share/man/man1; \
  install -m 0644 $(MAN_PAGES) $(DESTDIR)$(PREFIX)/share/man/man1/;
else
man:
	@$(MAKE) --no-print-directory MODE=release CROSS= man
endif
