# Sourced by the benchmarks: the line that states the machine a figure was measured on (this one
# is shared, so the load at the start goes with it).
machine_line() {
  echo "machine: $(nproc --all) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)," \
    "$(free -g | awk '/Mem/{print $2}') GiB, load $(cut -d' ' -f1-3 /proc/loadavg)"
}
