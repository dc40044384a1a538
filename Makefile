# desliver: one plain Makefile. Targets: all run test bench lint clean deps.
# Sources are found by wildcard, one library per layer:
#   core/   -> libdlcore.a   (geometry, engine; no I/O)
#   api/    -> libdlapi.a    (JSON, file formats; depends on core)
#   server/ -> libdlserver.a (daemon; depends on api, core)
#   cli/    -> bin/desliver  (the command line, links all of the above)
# Test binaries: tests/unit/test_*.c, each linked with every library and the
# TetGen oracle bridge (tests/oracle/).

CC      ?= cc
CXX     ?= g++
BUILD   ?= build
BIN     ?= $(BUILD)/bin
SAN     ?=
# -O3 in the plain build: the pass 16%, the builds 5-9% and the repair 5%
# faster at 1M points than -O2, the same bits (BENCHMARKS.md, run 22);
# the sanitizer builds keep -O2 (the ThreadSanitizer one sets -O1).
OPT     ?= $(if $(SAN),-O2,-O3)
WARN    := -Wall -Wextra -Werror -Wshadow -Wstrict-prototypes \
           -Wmissing-prototypes -Wwrite-strings
# Link-time optimisation in the plain build (not the sanitizer builds):
# the kernel's calls into the predicates and the repair's into the
# quality measures cross files, and inlining them took 4-6% off the 1M
# build and the repair, the same bits out (BENCHMARKS.md, run 22).
# gcc-ar indexes the archives' LTO objects.
LTO     ?= $(if $(SAN),,-flto=auto)
AR      := $(if $(LTO),gcc-ar,ar)
CFLAGS  := -std=c11 $(OPT) -g $(WARN) -D_DEFAULT_SOURCE -D_GNU_SOURCE \
           -MMD -MP -pthread $(SAN) $(LTO) $(EXTRA_CFLAGS)
CXXFLAGS:= -std=c++11 $(OPT) -g -Wall -Wextra -MMD -MP -pthread $(SAN)
LDFLAGS := -pthread $(SAN) $(LTO)
LIBS    := -lcjson -lmicrohttpd -lm
TESTLIBS:= -ltet -lstdc++ -lgmp

DEB_PKGS := build-essential pkg-config libmicrohttpd-dev libcjson-dev \
            libtet1.5-dev libgmp-dev curl jq libxml2-utils openssl valgrind \
            python3

CORE_SRC   := $(wildcard core/*.c)
API_SRC    := $(wildcard api/*.c)
SERVER_SRC := $(wildcard server/*.c)
CLI_SRC    := $(wildcard cli/*.c)
ORACLE_C   := $(wildcard tests/oracle/*.c)
ORACLE_CXX := $(wildcard tests/oracle/*.cpp)
TEST_SRC   := $(wildcard tests/unit/test_*.c)
BENCH_SRC  := $(wildcard bench/*.c)

obj = $(patsubst %.c,$(BUILD)/%.o,$(1))
CORE_LIB   := $(BUILD)/libdlcore.a
API_LIB    := $(BUILD)/libdlapi.a
SERVER_LIB := $(BUILD)/libdlserver.a
ORACLE_OBJ := $(call obj,$(ORACLE_C)) \
              $(patsubst %.cpp,$(BUILD)/%.o,$(ORACLE_CXX))
TESTS      := $(patsubst tests/unit/%.c,$(BUILD)/tests/%,$(TEST_SRC))
BENCHES    := $(patsubst bench/%.c,$(BUILD)/bench/%,$(BENCH_SRC))
DESLIVER   := $(BIN)/desliver

.PHONY: all run test test-fast bench lint clean deps tests
all: $(DESLIVER)
	@if [ "$(BUILD)" = build ]; then mkdir -p bin && \
	  ln -sf ../$(DESLIVER) bin/desliver; fi

$(BUILD)/%.o: %.c
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) -Icore -Iapi -Iserver -c $< -o $@

$(BUILD)/%.o: %.cpp
	@mkdir -p $(dir $@)
	$(CXX) $(CXXFLAGS) -Icore -c $< -o $@

$(CORE_LIB): $(call obj,$(CORE_SRC))
	$(AR) rcs $@ $^
$(API_LIB): $(call obj,$(API_SRC))
	$(AR) rcs $@ $^
$(SERVER_LIB): $(call obj,$(SERVER_SRC))
	$(AR) rcs $@ $^

LAYERS := $(SERVER_LIB) $(API_LIB) $(CORE_LIB)

# api/openapi.yaml compiled into the binary, so that an installed daemon
# serves its own API description (server/embed.h).
EMBED_OBJ := $(BUILD)/gen/openapi_embed.o
$(BUILD)/gen/openapi_embed.c: api/openapi.yaml
	@mkdir -p $(dir $@)
	{ echo '#include "embed.h"'; echo 'static const unsigned char doc[] = {'; \
	  od -An -v -tx1 $< | sed 's/\([0-9a-f][0-9a-f]\)/0x\1,/g'; echo '};'; \
	  echo 'const char *dls_openapi_embedded(size_t *len)'; \
	  echo '{ *len = sizeof doc; return (const char *)doc; }'; } > $@
$(EMBED_OBJ): $(BUILD)/gen/openapi_embed.c
	$(CC) $(CFLAGS) -Iserver -c $< -o $@

$(DESLIVER): $(call obj,$(CLI_SRC)) $(EMBED_OBJ) $(LAYERS)
	@mkdir -p $(dir $@)
	$(CC) $(LDFLAGS) $^ $(LIBS) -o $@

$(BUILD)/tests/%: $(BUILD)/tests/unit/%.o $(ORACLE_OBJ) $(LAYERS)
	@mkdir -p $(dir $@)
	$(CXX) $(LDFLAGS) $^ $(LIBS) $(TESTLIBS) -o $@

$(BUILD)/bench/%: $(BUILD)/bench/%.o $(ORACLE_OBJ) $(LAYERS)
	@mkdir -p $(dir $@)
	$(CXX) $(LDFLAGS) $^ $(LIBS) $(TESTLIBS) -o $@

tests: $(TESTS) $(DESLIVER)

# Installs the Debian packages that are missing (needs root, as on a fresh
# Debian 12 machine); does nothing when all are present.
deps:
	@missing=""; for p in $(DEB_PKGS); do \
	  dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  echo "installing:$$missing"; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive \
	    apt-get install -y -qq $$missing; fi

# Everything: the plain build, then the ASan+UBSan build, then the
# ThreadSanitizer build of the server, each running the suites; the runner
# sums the per-binary counts into one "N passed, N failed" line.
test: deps
	$(MAKE) all tests
	$(MAKE) BUILD=build-asan \
	  SAN="-fsanitize=address,undefined -fno-omit-frame-pointer \
	  -fno-sanitize-recover=all" tests
	$(MAKE) BUILD=build-tsan OPT=-O1 \
	  SAN="-fsanitize=thread" build-tsan/bin/desliver
	sh tests/run.sh

test-fast: tests
	DL_TEST_FAST=1 sh tests/run.sh build

bench: deps $(BENCHES) $(DESLIVER)
	sh bench/run.sh

run: deps all
	$(DESLIVER) serve --listen 127.0.0.1:8080

lint:
	@! grep -nE '#include *[<"](cjson|microhttpd)' core/*.c core/*.h \
	  || (echo "core/ must not include cJSON or libmicrohttpd"; exit 1)
	@echo "lint: ok"

clean:
	rm -rf build build-asan build-tsan bin

-include $(shell find $(BUILD) -name '*.d' 2>/dev/null)
