#!/usr/bin/perl
# own_flight_log.pl FLIGHT_ID LOG BUS_LOG
# Keeps one flight's messages in an LCM log recorded on a bus that other flights shared (a forced
# --lcm-url): every project message carries its flight id as the field after utime, at byte 16 of
# the encoding (8-byte type fingerprint, int64 utime, int64 flight_id; big-endian). Events of
# another non-zero flight id are left out; everything else (this flight's, id 0, messages shorter
# than 24 bytes such as LCM_SELF_TEST) is kept. When something was left out, LOG moves to BUS_LOG
# (all that was heard) and LOG is rewritten with this flight's events, renumbered; otherwise LOG
# is left as it is. Prints one line saying which.
# Event layout (LCM eventlog): u32 sync 0xEDA1DA01, i64 event number, i64 timestamp [us],
# i32 channel length, i32 data length, channel, data.
use strict;
use warnings;

my ($own, $log, $bus) = @ARGV;
die "usage: own_flight_log.pl FLIGHT_ID LOG BUS_LOG\n" unless defined $bus && $own =~ /^\d+$/;
my $tmp = "$log.own.$$";
open(my $in, '<:raw', $log) or die "own_flight_log: $log: $!\n";
open(my $out, '>:raw', $tmp) or die "own_flight_log: $tmp: $!\n";

sub read_n {
  my ($fh, $n) = @_;
  my $buf = '';
  while (length($buf) < $n) {
    my $got = read($fh, $buf, $n - length($buf), length($buf));
    die "own_flight_log: read $log: $!\n" unless defined $got;
    last if $got == 0;
  }
  return $buf;
}

my ($kept, $event) = (0, 0);
my %foreign;    # flight id => events left out
while (1) {
  my $head = read_n($in, 28);
  last if length($head) < 28;    # end of the log (a truncated last event is dropped)
  my ($sync, undef, $utime, $clen, $dlen) = unpack('N q> q> l> l>', $head);
  die "own_flight_log: $log: bad sync word at event $event\n" unless $sync == 0xEDA1DA01;
  my $body = read_n($in, $clen + $dlen);
  last if length($body) < $clen + $dlen;
  ++$event;
  my $id = $dlen >= 24 ? unpack('q>', substr($body, $clen + 16, 8)) : 0;
  if ($id != 0 && $id != $own) {
    ++$foreign{$id};
    next;
  }
  print $out pack('N q> q> l> l>', 0xEDA1DA01, $kept++, $utime, $clen, $dlen), $body;
}
close($in);
close($out) or die "own_flight_log: $tmp: $!\n";

my $left_out = 0;
$left_out += $_ for values %foreign;
if ($left_out == 0) {
  unlink($tmp);
  print "[fly] flight.lcmlog: no other flight heard on the bus ($kept events)\n";
  exit 0;
}
rename($log, $bus) or die "own_flight_log: $log -> $bus: $!\n";
rename($tmp, $log) or die "own_flight_log: $tmp -> $log: $!\n";
# The ids heard most, a few of them: anything else on the bus (malformed traffic) has many.
my @ids = sort { $foreign{$b} <=> $foreign{$a} || $a <=> $b } keys %foreign;
my $named = join(', ', map { "$_ ($foreign{$_})" } @ids[0 .. ($#ids < 2 ? $#ids : 2)]);
$named .= ', ...' if @ids > 3;
printf "[fly] the bus carried other flights too: %d events under %d other flight id%s (%s); "
  . "flight.lcmlog keeps this flight's %d events, bus.lcmlog all %d\n",
  $left_out, scalar(@ids), @ids == 1 ? '' : 's', $named, $kept, $event;
