# host/: the C++17 solver. host/lib/*/*.cc is libvsncal.a (camera models,
# dataset I/O, wand identification, calibration, ...); host/cli/*.cc is the
# vsncal binary, one file per subcommand (each registers itself, see
# host/cli/command.h).
HOST_SRCS := $(wildcard host/lib/*/*.cc)
HOST_LIB := $(OBJ)/libvsncal.a
# libcivetweb-dev ships no pkg-config file; its CMake config links -ldl.
CIVETWEB_LIBS := -lcivetweb -ldl
HOST_LIBS := $(CERES_LIBS) $(OPENCV_LIBS) $(LCM_LIBS) $(CIVETWEB_LIBS) -lm
CLI_SRCS := $(wildcard host/cli/*.cc)
VSNCAL := $(BIN)/vsncal

$(HOST_LIB): $(call objs_of,$(HOST_SRCS))
	@mkdir -p $(@D)
	$(AR) rcs $@ $^

ifneq ($(CLI_SRCS),)
# The subcommand objects are linked directly (not from an archive) so that
# their static registrations are kept.
$(VSNCAL): $(call objs_of,$(CLI_SRCS)) $(HOST_LIB) $(PROTO_LIB)
	@mkdir -p $(@D)
	$(CXX) $(LDFLAGS) $^ $(HOST_LIBS) -o $@
BINARIES += $(VSNCAL)
endif

# The version string (Makefile: VERSION_H).
$(OBJ)/host/cli/main.cc.o: $(VERSION_H)

# The live page of `--http` (host/web/console.html) as a C++ raw string,
# included by host/lib/console/console_page.cc.
CONSOLE_PAGE_INC := $(GEN)/cpp/console_page.inc
$(CONSOLE_PAGE_INC): host/web/console.html $(GEN_STAMP)
	@mkdir -p $(@D)
	@{ printf 'R"VSNPAGE('; cat $<; printf ')VSNPAGE"\n'; } >$@.new && mv $@.new $@
$(OBJ)/host/lib/console/console_page.cc.o: $(CONSOLE_PAGE_INC)
