set terminal pngcairo size 1000,760 font 'Sans,11'
set grid
set output 'docs/results/ibvs-baseline/gate_image.png'
set title 'Gate reaching: true feature track in the real image, PCVPC (solid) vs IBVS (dashed)'
set xlabel 's_x = x/z [-]'
set ylabel 's_y = y/z [-] (down)'
set xrange [-1.311:1.311]
set yrange [0.9832:-0.9832]
set object 1 rect from -1.192,-0.8939 to 1.192,0.8939 fs empty border lc rgb 'black'
set object 2 rect from -0.9,-0.5 to 0.9,0.5 fs empty border lc rgb 'red' dt 2
set key outside right
plot 'docs/results/ibvs-baseline/track_gate_start1_pcvpc.dat' u 5:6 w l lw 2 lc 1 t 'pcvpc start 1', 'docs/results/ibvs-baseline/track_gate_start1_ibvs.dat' u 5:6 w l lw 2 dt 2 lc 1 t 'ibvs start 1', 'docs/results/ibvs-baseline/track_gate_start2_pcvpc.dat' u 5:6 w l lw 2 lc 2 t 'pcvpc start 2', 'docs/results/ibvs-baseline/track_gate_start2_ibvs.dat' u 5:6 w l lw 2 dt 2 lc 2 t 'ibvs start 2', 'docs/results/ibvs-baseline/track_gate_start3_pcvpc.dat' u 5:6 w l lw 2 lc 3 t 'pcvpc start 3', 'docs/results/ibvs-baseline/track_gate_start3_ibvs.dat' u 5:6 w l lw 2 dt 2 lc 3 t 'ibvs start 3', 'docs/results/ibvs-baseline/track_gate_start4_pcvpc.dat' u 5:6 w l lw 2 lc 4 t 'pcvpc start 4', 'docs/results/ibvs-baseline/track_gate_start4_ibvs.dat' u 5:6 w l lw 2 dt 2 lc 4 t 'ibvs start 4', 'docs/results/ibvs-baseline/track_gate_start5_pcvpc.dat' u 5:6 w l lw 2 lc 5 t 'pcvpc start 5', 'docs/results/ibvs-baseline/track_gate_start5_ibvs.dat' u 5:6 w l lw 2 dt 2 lc 5 t 'ibvs start 5'
