# Turn a text file into a C string constant (hex bytes, so no escaping is needed).
file(READ ${IN} hex HEX)
string(REGEX REPLACE "([0-9a-f][0-9a-f])" "0x\\1," bytes "${hex}")
file(WRITE ${OUT} "/* generated from ${IN} */\nconst char gr_default_scenario[] = {${bytes} 0x00};\n")
