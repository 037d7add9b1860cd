build/app/vcnav-cli bench phantom:colon --size 512x512 --threads 2 --modes prc,dfb,leap,oracle,vtk --repeat 3 --frames 0:30 --json /tmp/t2/colon-512x512-t2.json
