#!/bin/sh
# count.sh: instructions per controller step on Cortex-M4F/M3 under qemu.
#   bench/codegen/count.sh CTRL_DIR [m4f|m3] [NSTEP]
# Builds step_main.c against the generated folder twice (NSTEP and 0
# steps), runs each under qemu with one instruction per translation block
# and the exec trace (-singlestep -d exec,nochain), and prints
# (lines(N) - lines(0)) / N: executed instructions per output + update.
set -e
CTRL=$(cd "$1" && pwd)
T=${2:-m4f}
N=${3:-200}
PFX=$(basename "$CTRL")
HERE=$(cd "$(dirname "$0")" && pwd)
TOP=$HERE/../..
B=${BUILD:-/tmp/pz-count-$T-$PFX}
mkdir -p "$B"
if [ "$T" = m4f ]; then
  CPU="-mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16"; M=mps2-an386
else
  CPU="-mcpu=cortex-m3 -mthumb -mfloat-abi=soft"; M=mps2-an385
fi
CRT0=$(arm-none-eabi-gcc $CPU --specs=rdimon.specs -print-file-name=rdimon-crt0.o)
for n in 0 "$N"; do
  arm-none-eabi-gcc $CPU -std=c99 -O2 -I"$CTRL" -DPFX="$PFX" \
    -DPFX_H="\"$PFX.h\"" -DNSTEP=$n --specs=rdimon.specs -nostartfiles \
    -T "$TOP/runtime/targets/cortexm/mps2.ld" -o "$B/step$n.elf" "$CRT0" \
    "$HERE/step_main.c" "$CTRL/$PFX.c" "$CTRL/${PFX}_data.c" \
    "$TOP/runtime/targets/cortexm/startup.c" -lm
  qemu-system-arm -M $M -nographic -monitor none -singlestep \
    -semihosting-config enable=on,target=native -d exec,nochain \
    -D "$B/trace$n.txt" -kernel "$B/step$n.elf" > /dev/null
done
a=$(grep -c '^Trace' "$B/trace0.txt")
b=$(grep -c '^Trace' "$B/trace$N.txt")
echo "$PFX $T: $(( (b - a) / N )) instructions per step (output + update)"
arm-none-eabi-size "$B/step$N.elf" | tail -1
