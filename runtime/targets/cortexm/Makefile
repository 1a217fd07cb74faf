# Cortex-M deploy harness: cross-compile a generated controller folder and
# run its test vectors under qemu with semihosting.
#
#   make -f runtime/targets/cortexm/Makefile CTRL=out/funnel/codegen/ctrl \
#        TARGET=m4f run        # Cortex-M4F, mps2-an386 (float or fixed)
#   ... TARGET=m3 run          # Cortex-M3,  mps2-an385 (fixed; float soft)
#
# The example main (main.c of the folder) runs the vectors and prints one
# line ending in "ok" or "FAIL"; `run` fails unless it says ok.  BUILD is
# where the objects go (default: /tmp/pz-cortexm-<target>).
HERE := $(dir $(lastword $(MAKEFILE_LIST)))
CTRL ?= $(error set CTRL to the generated folder codegen/<prefix>)
TARGET ?= m4f
PREFIX ?= $(notdir $(abspath $(CTRL)))
BUILD ?= /tmp/pz-cortexm-$(TARGET)-$(PREFIX)
CC = arm-none-eabi-gcc
SIZE = arm-none-eabi-size
QEMU = qemu-system-arm

ifeq ($(TARGET),m4f)
  CPU = -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16
  MACHINE = mps2-an386
else ifeq ($(TARGET),m3)
  CPU = -mcpu=cortex-m3 -mthumb -mfloat-abi=soft
  MACHINE = mps2-an385
else
  $(error TARGET must be m4f or m3)
endif

CFLAGS = $(CPU) -std=c99 -O2 -Wall -Wextra -Wpedantic -Wconversion -Werror \
         -ffunction-sections -fdata-sections
LDFLAGS = $(CPU) --specs=rdimon.specs -T $(HERE)mps2.ld -nostartfiles \
          -Wl,--gc-sections -Wl,-Map=$(BUILD)/$(PREFIX).map
# newlib's crt0 from rdimon.specs supplies _start (called from pz_reset)
CRT0 = $(shell $(CC) $(CPU) --specs=rdimon.specs -print-file-name=rdimon-crt0.o)

ELF = $(BUILD)/$(PREFIX)_$(TARGET).elf

all: $(ELF)

$(BUILD)/%.o: $(CTRL)/%.c
	@mkdir -p $(BUILD)
	$(CC) $(CFLAGS) -I$(CTRL) -c -o $@ $<

$(BUILD)/startup.o: $(HERE)startup.c
	@mkdir -p $(BUILD)
	$(CC) $(CPU) -std=c99 -O2 -Wall -Wextra -c -o $@ $<

OBJS = $(BUILD)/$(PREFIX).o $(BUILD)/$(PREFIX)_data.o \
       $(BUILD)/$(PREFIX)_vectors.o $(BUILD)/main.o $(BUILD)/startup.o

$(ELF): $(OBJS)
	$(CC) $(LDFLAGS) -o $@ $(CRT0) $(OBJS) -lm
	$(SIZE) $(BUILD)/$(PREFIX).o $(BUILD)/$(PREFIX)_data.o $@

run: $(ELF)
	timeout 120 $(QEMU) -M $(MACHINE) -nographic -monitor none \
	  -semihosting-config enable=on,target=native -kernel $(ELF) \
	  | tee $(BUILD)/run.txt
	grep -q ': ok$$' $(BUILD)/run.txt

clean:
	rm -rf $(BUILD)

.PHONY: all run clean
