set terminal pngcairo size 1000,760 font 'Sans,11'
set grid
set output 'docs/results/success-rate/features_v6_with.png'
set title 'Feature in the image, 6 m/s, with perception objective (20/20 succeeded)'
set xlabel 's_x = x/z [-]'
set ylabel 's_y = y/z [-] (down)'
set xrange [-1.311:1.311]
set yrange [0.9832:-0.9832]
set object 1 rect from -1.192,-0.8939 to 1.192,0.8939 fs empty border lc rgb 'black'
set object 2 rect from -0.9,-0.5 to 0.9,0.5 fs empty border lc rgb 'red' dt 2
set cblabel 'distance [m]'
set palette rgb 33,13,10
plot 'docs/results/success-rate/features_v6_with.dat' u 1:2:3 w p pt 7 ps 0.3 lc palette notitle
