set -e
S=seat-env
E="--effect free_play:free_play_m=0.003,free_play_hold=1 --effect mount_compliance:k_mount=6e4,c_mount=0"
$S simulate --load 55 --controller constant --u 0 --rms 1.36 --duration 60 --seed 1 --out fit --name c0-55kg $E
$S simulate --load 90 --controller skyhook --rms 1.02 --duration 60 --seed 2 --out fit --name sky-90kg $E
$S simulate --load 55 --controller skyhook --rms 1.91 --duration 60 --seed 3 --out fit --name sky-55kg $E
$S simulate --load 90 --controller constant --u 3 --rms 1.91 --duration 60 --seed 4 --out fit --name c3-90kg $E
$S simulate --load 90 --controller skyhook --rms 1.36 --duration 60 --seed 5 --out hold --name sky-90kg-h $E
$S simulate --load 55 --controller constant --u 1 --rms 1.02 --duration 60 --seed 6 --out hold --name c1-55kg-h $E
