# The C and C++ examples of libidim: `make -C examples/c` builds the library (cargo) and
# ilic_loop (C) and ilic_loop_cpp (C++) with the system's compilers; `make -C examples/c
# sanitize` builds them under AddressSanitizer and ThreadSanitizer.
ROOT := $(abspath $(dir $(lastword $(MAKEFILE_LIST)))/../..)
TARGET_DIR ?= $(or $(CARGO_TARGET_DIR),$(ROOT)/target)
LIB := $(TARGET_DIR)/release/libidim.a
# What the Rust static library needs (`cargo rustc -p idim-capi --crate-type staticlib --
# --print native-static-libs`); fontconfig and freetype come with the report's font rendering.
LIBS := -lfontconfig -lfreetype -lgcc_s -lutil -lrt -lpthread -lm -ldl -lc
CC ?= cc
CXX ?= c++
CFLAGS ?= -O2 -g
CXXFLAGS ?= -O2 -g
WARN := -Wall -Wextra
INC := -I$(ROOT)/include

all: ilic_loop ilic_loop_cpp

.PHONY: all lib sanitize clean ilic_loop_tsan
lib:
	cargo build --release -p idim-capi --manifest-path $(ROOT)/Cargo.toml

$(LIB): lib

ilic_loop: ilic_loop.c alloc_count.c alloc_count.h $(ROOT)/include/idim.h $(LIB)
	$(CC) $(CFLAGS) $(WARN) $(INC) -o $@ ilic_loop.c alloc_count.c $(LIB) $(LIBS)

ilic_loop_cpp: ilic_loop.cpp alloc_count.c alloc_count.h $(ROOT)/include/idim.h $(LIB)
	$(CC) $(CFLAGS) $(WARN) -c -o alloc_count_cpp.o alloc_count.c
	$(CXX) $(CXXFLAGS) $(WARN) -std=c++17 $(INC) -o $@ ilic_loop.cpp alloc_count_cpp.o $(LIB) $(LIBS)

# Sanitizers bring their own malloc: the allocation count is left out of these builds.
sanitize: ilic_loop_asan ilic_loop_tsan

ilic_loop_asan: ilic_loop.c alloc_count.c $(LIB)
	$(CC) -O1 -g -fsanitize=address,undefined -fno-omit-frame-pointer -DIDIM_NO_ALLOC_COUNT $(WARN) $(INC) -o $@ ilic_loop.c alloc_count.c $(LIB) $(LIBS)

# ThreadSanitizer must see the library's atomics: TSAN_LIB is libidim.a built with
# `-Zsanitizer=thread -Zbuild-std` (nightly) and TSAN_RT Rust's runtime for it (check.sh sets
# both). The C program itself is one thread and is not instrumented.
TSAN_LIB ?= $(LIB)
TSAN_RT ?=
ilic_loop_tsan: ilic_loop.c alloc_count.c $(TSAN_LIB)
	$(CC) -O1 -g -DIDIM_NO_ALLOC_COUNT $(WARN) $(INC) -o $@ ilic_loop.c alloc_count.c $(TSAN_LIB) -Wl,--whole-archive $(TSAN_RT) -Wl,--no-whole-archive $(LIBS) -lstdc++

clean:
	rm -f ilic_loop ilic_loop_cpp ilic_loop_asan ilic_loop_tsan alloc_count_cpp.o
