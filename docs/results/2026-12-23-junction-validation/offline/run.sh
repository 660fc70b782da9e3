#!/usr/bin/env bash
# The offline check of the junction-town round (thesis 4.2.2): can the model
# predict the tuned auto-pilot from GIST when trained offline on every frame?
cd "$(dirname "$0")/../.."
exec 9>runs/val-new/.queue.lock
flock 9
S=./target/release/supervisor
for t in town1 urban:101 rural:201; do
  d=runs/offline/rec-${t/:/-}
  [ -f $d/record.json ] || $S record --town $t --hz 10 --out $d --force --quiet
done
G="--gammas 0.05 --qs 7 --ks 7,9,15 --epochs 1,4,16 --rules 8,16 --order random --plots 0"
[ -f runs/offline/tune-val-r1/tune.md ] || $S tune --data runs/offline/rec-town1 --test runs/offline/rec-urban-101,runs/offline/rec-rural-201 $G --steer-range=-1,1 --out runs/offline/tune-val-r1 --force --quiet --no-write-range
[ -f runs/offline/tune-val-r03/tune.md ] || $S tune --data runs/offline/rec-town1 --test runs/offline/rec-urban-101,runs/offline/rec-rural-201 $G --steer-range=-0.3,0.3 --out runs/offline/tune-val-r03 --force --quiet --no-write-range
[ -f runs/offline/tune-self-r1/tune.md ] || $S tune --data runs/offline/rec-town1 --test runs/offline/rec-town1 $G --steer-range=-1,1 --out runs/offline/tune-self-r1 --force --quiet --no-write-range
