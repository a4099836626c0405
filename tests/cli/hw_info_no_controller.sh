#!/usr/bin/env bash
# hw-info on a rig file whose controller is not there: a clear error with the rig file's
# location and the address, nothing else. The address is a loopback port that perl keeps
# bound but not listening for the whole test, so nothing can answer there (a fixed port such
# as the shipped file's 50000 may be taken by an emulator another test started).
#   tests/cli/hw_info_no_controller.sh IPAMACS SOURCE_DIR WORK_DIR
set -euo pipefail
IPAMACS="$1"; SRC="$2"; WORK="$3"
mkdir -p "$WORK"; cd "$WORK"
exec perl -MSocket -e '
  my ($ipamacs, $src) = @ARGV;
  socket(my $s, PF_INET, SOCK_STREAM, 0) or die "socket: $!";
  bind($s, pack_sockaddr_in(0, inet_aton("127.0.0.1"))) or die "bind: $!";
  my ($port) = unpack_sockaddr_in(getsockname($s));
  # The shipped file, line for line, with the closed port and its base made absolute.
  open(my $in, "<", "$src/data/rig/gcs_emulator.toml") or die "$!";
  open(my $out, ">", "gcs_closed.toml") or die "$!";
  while (<$in>) {
    s/127\.0\.0\.1:50000/127.0.0.1:$port/;
    s/^base = "reference\.toml"/base = "$src\/data\/rig\/reference.toml"/;
    print $out $_;
  }
  close($out);
  system($ipamacs, "hw-info", "--rig", "gcs_closed.toml");  # the socket stays bound meanwhile
  exit($? >> 8);' "$IPAMACS" "$SRC"
