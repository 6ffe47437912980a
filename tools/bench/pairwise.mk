# tools/bench/pairwise.mk: the pairwise stage (CalibrateAllPairs) with the
# k-means++ pre-sample and the partner limit against every pair on all
# common frames; `make bench` runs it, JSON in build/bench/pairwise.json.
PAIRWISE_BENCH := $(OBJ)/tools/bench/pairwise_bench
$(PAIRWISE_BENCH): $(OBJ)/tools/bench/pairwise_bench.cc.o $(SIM_LIB) $(HOST_LIB) $(PROTO_LIB)
	@mkdir -p $(@D)
	$(CXX) $(LDFLAGS) $^ $(HOST_LIBS) -o $@
BENCHES += $(PAIRWISE_BENCH)
