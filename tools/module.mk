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

bench:
	@$(MAKE) --no-print-directory MODE=release all $(BENCHES)
	@mkdir -p $(BUILD)/bench
	@printf "%s\n" $(BENCHES) > $(BUILD)/release/bench.list
	@bash tools/run_bench.sh $(BUILD)

# The version string (Makefile: VERSION_H).
$(OBJ)/tools/vsnsim/main.cc.o: $(VERSION_H)
