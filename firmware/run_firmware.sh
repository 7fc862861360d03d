#!/usr/bin/env bash
# make firmware: build the bare-metal images (Cortex-M4F, float and double) and the host reference, check that no
# heap / printf symbol is linked, run both images under QEMU (mps2-an386, semihosting) and compare with the host.
# Exits non-zero on any build failure, forbidden symbol, QEMU failure or timeout, or disagreement.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${FIRMWARE_BUILD:-build-firmware}
TIMEOUT=${FIRMWARE_TIMEOUT:-120}
EIGEN_INC=${EIGEN_INC:-/usr/include/eigen3}
mkdir -p "$OUT"
CPU="-mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16"
CXXFLAGS="-std=c++17 $CPU -Os -fno-exceptions -fno-rtti -fno-threadsafe-statics -fno-use-cxa-atexit \
  -ffunction-sections -fdata-sections -DNDEBUG -DEIGEN_NO_DEBUG -Wall -Wextra -Werror -Iinclude -I$EIGEN_INC \
  -fstack-usage -fcallgraph-info=su"
LDFLAGS="$CPU --specs=nano.specs -nostartfiles -T firmware/mps2_an386.ld -Wl,--gc-sections"
# Symbols that must not be in the image: the heap, stdio formatting, and the newlib syscall stub that grows it.
FORBIDDEN='^(malloc|free|calloc|realloc|_malloc_r|_free_r|_calloc_r|_realloc_r|_sbrk|_sbrk_r|sbrk|printf|fprintf|sprintf|snprintf|vfprintf|_vfprintf_r|_printf_r|_svfprintf_r|iprintf|fiprintf|puts|__assert_func|operator new|operator delete|_Znwj|_Znaj|_ZdlPv|_ZdaPv|_ZdlPvj)$'

arm-none-eabi-gcc $CPU -Os -Wall -Wextra -Werror -fstack-usage -fcallgraph-info=su -c firmware/startup_mps2.c \
  -o "$OUT/startup.o" -dumpbase "$OUT/startup.c"
status=0
# Images: float and double (plan() of the CM planner), and double_frontdoor (the same plan through the front door,
# make_model + plan(Model, PlanRequest): double only, as the front door can fall back to the general planners).
IMAGES="double float double_frontdoor"
for s in $IMAGES; do
  obj="$OUT/ffplan_firmware_$s.o" elf="$OUT/ffplan_firmware_$s.elf"
  scalar=${s%_frontdoor}
  fd=0; [ "$s" != "$scalar" ] && fd=1
  # -dumpbase puts the .su / .ci files next to the object, named after the image.
  arm-none-eabi-g++ $CXXFLAGS -DFFPLAN_FW_SCALAR=$scalar -DFFPLAN_FW_FRONT_DOOR=$fd -c firmware/ffplan_firmware.cpp \
    -o "$obj" -dumpbase "$OUT/ffplan_firmware_$s.cpp"
  arm-none-eabi-g++ $LDFLAGS -Wl,-Map="$OUT/ffplan_firmware_$s.map" "$obj" "$OUT/startup.o" -lm -o "$elf"
  if arm-none-eabi-nm -C "$elf" | awk '{ $1 = ""; $2 = ""; sub(/^  /, ""); print }' | sed 's/(.*//' |
       grep -E "$FORBIDDEN"; then
    echo "FAILED: $elf links heap or printf symbols (above)" >&2
    exit 1
  fi
  echo "$elf: no malloc/free/printf/_sbrk symbols"
done
arm-none-eabi-size "$OUT"/ffplan_firmware_{float,double,double_frontdoor}.elf
# Worst-case stack from -fstack-usage / -fcallgraph-info (fails on an unbounded cycle or an indirect call).
# real_roots_in recurses on p' down to degree 2: at most 10 frames for the capacity-12 polynomials (degree <= 11).
for s in $IMAGES; do
  python3 firmware/stack_usage.py "$OUT/ffplan_firmware_$s.elf" "$OUT/ffplan_firmware_$s.cpp.ci" "$OUT/startup.c.ci" \
    --recursion real_roots_in=10 | tee "$OUT/stack_$s.txt"
done

# Host reference: the same source, host compiler, double.
${CXX:-g++} -std=c++17 -O2 -Wall -Wextra -Werror -Iinclude -I"$EIGEN_INC" firmware/ffplan_firmware.cpp \
  -o "$OUT/ffplan_host_reference"
"./$OUT/ffplan_host_reference" > "$OUT/host_double.txt"

for s in $IMAGES; do
  log="$OUT/qemu_$s.txt"
  rc=0
  timeout "$TIMEOUT" qemu-system-arm -machine mps2-an386 -nographic -monitor none -serial none \
    -semihosting-config enable=on,target=native -kernel "$OUT/ffplan_firmware_$s.elf" > "$log" 2>&1 || rc=$?
  if [ "$rc" != 0 ]; then
    echo "FAILED: $s image under QEMU exited with $rc (124 = timeout after ${TIMEOUT}s); its output:" >&2
    tail -n 20 "$log" >&2
    status=1
    continue
  fi
  grep -E '^stack_used_bytes' "$log" | sed "s/^/$s image: /" || true
  python3 firmware/compare.py "$OUT/host_double.txt" "$log" "${s%_frontdoor}" || status=1
done
exit $status
