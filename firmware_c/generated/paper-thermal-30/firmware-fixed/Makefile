# Makefile - build the generated firmware of paper-thermal-30 (fixed).
#
# case:              paper-thermal-30
# design.json:       sha256 41df2ac9d38a3263bca44a7d91487458933a5f38d13beb81ab01c1c4cbdaf54b
# design generator:  flutterquell 0.1.0 (design.json generator.version)
# code generator:    flutterquell codegen 0.1.0
# numeric type:      fixed (32-bit Q-format data, 64-bit accumulators; fq_paper_thermal_30_q_q)
# Generated file: do not edit; regenerate with `flutterquell codegen DIR --type fixed --prefix fq_paper_thermal_30_q` (formats from signal_ranges.json).
#
#   make test        host build with $(CC) and run the test vectors (exit status 0 = pass)
#   make cortex-m4   object files for a Cortex-M4F with arm-none-eabi-gcc, and their size
#   make cortex-m3   object files for a Cortex-M3 (no FPU, soft-float ABI), and their size
#   make clean
# Note: the Cortex-M4F FPU (fpv4-sp-d16) is single precision; a double build is emulated in
# software there (generate with --type float for the target); --type fixed uses integer
# arithmetic only (any Cortex-M, no FPU needed).

CC ?= cc
WARN = -Wall -Wextra -Wpedantic -Wconversion -Wdouble-promotion -Werror
CFLAGS ?= -O2

ARM_CC ?= arm-none-eabi-gcc
ARM_SIZE ?= arm-none-eabi-size
ARM_CFLAGS ?= -mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard -Os -ffunction-sections -fdata-sections
ARM_M3_CFLAGS ?= -mcpu=cortex-m3 -mthumb -mfloat-abi=soft -Os -ffunction-sections -fdata-sections

SRCS = controller.c shunt.c
HDRS = controller.h shunt.h fq_paper_thermal_30_q_controller.h fq_paper_thermal_30_q_shunt.h fq_util.h
ARM_OBJS = build-m4/controller.o build-m4/shunt.o
ARM_M3_OBJS = build-m3/controller.o build-m3/shunt.o

.PHONY: all test cortex-m4 cortex-m3 clean

all: test_runner

test_runner: test_runner.c test_vectors.h $(SRCS) $(HDRS)
	$(CC) -std=c99 $(CFLAGS) $(WARN) -o $@ test_runner.c $(SRCS) $(LDLIBS)

test: test_runner
	./test_runner

cortex-m4: $(ARM_OBJS)
	$(ARM_SIZE) $(ARM_OBJS)

build-m4/%.o: %.c $(HDRS)
	@mkdir -p build-m4
	$(ARM_CC) -std=c99 $(ARM_CFLAGS) $(WARN) -c $< -o $@

cortex-m3: $(ARM_M3_OBJS)
	$(ARM_SIZE) $(ARM_M3_OBJS)

build-m3/%.o: %.c $(HDRS)
	@mkdir -p build-m3
	$(ARM_CC) -std=c99 $(ARM_M3_CFLAGS) $(WARN) -c $< -o $@

clean:
	rm -f test_runner
	rm -rf build-m4 build-m3
