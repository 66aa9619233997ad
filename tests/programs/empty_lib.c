/* empty_lib.c - a library with nothing in it, for a program to load and unload (dlopen,
 * dlclose), changing the loader's object list. gcc -shared -fPIC empty_lib.c -o libempty.so */
int empty_lib_marker;
