# bench/sensitivity.gp -- docs/sensitivity.png: the sticking fraction of each variant with its
# 95 % Wilson interval (bench/sensitivity.sh passes datafile, outfile, nvar, band_lo, band_hi, phi, vel).
set terminal pngcairo size 900,500 font ",11"
set output outfile
set ylabel "P(stick)"
set yrange [0:1]
set key off
set grid ytics
set xtics noenhanced
# nvar, band_lo, band_hi, phi, vel: from bench/sensitivity.sh (the default's interval as a band)
set xrange [-0.5:nvar - 0.5]
set object 1 rect from graph 0, first band_lo to graph 1, first band_hi fc rgb "#dde8f5" fs solid 0.6 noborder behind
set arrow 1 from graph 0, first 0.5 to graph 1, first 0.5 nohead dt 2 lc rgb "gray40"
set title sprintf("Sticking fraction at R_{agg}/r_1 = 10, {/Symbol f} = %s, %s m/s (ice, head-on CPE), 95 %% Wilson intervals", phi, vel)
plot datafile using 1:3:4:5:xtic(2) with yerrorbars pt 7 ps 1.5 lw 2 lc rgb "#1f4e9a"
