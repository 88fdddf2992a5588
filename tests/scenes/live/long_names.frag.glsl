void main() { fragColor = vec4(a_rather_long_parameter_name_that_must_fit); }
